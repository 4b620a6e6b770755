#!/usr/bin/env python3
"""Runs a simulator scenario through the LviSlam facade from Python, prints its ATE against the
simulator's ground truth, writes the trajectories (TUM), the map (PLY) and a viewer page.

    PYTHONPATH=build/python python3 examples/python/run_scenario.py --scenario parking --out out_py
    PYTHONPATH=build/python python3 examples/python/run_scenario.py --scenario campus --out out_campus

Without lvi::slam (lvi_slam.HAVE_SLAM False) it runs LioOdometry and builds the map from the
sweeps placed at the estimated poses.
"""
import argparse
import os
import sys
import time

import numpy as np

import lvi_slam


def voxel_downsample(xyz, voxel):
    """One point (the first) per voxel of `voxel` metres."""
    keys = np.floor(xyz / voxel).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return xyz[np.sort(first)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="parking", help=", ".join(lvi_slam.sim.scenario_names()))
    ap.add_argument("--duration", type=float, default=0.0, help="[s] 0: the whole scenario")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--map-voxel", type=float, default=0.2, help="[m] voxel of the written map")
    ap.add_argument("--out", default="lvi_py_out")
    ap.add_argument("--no-viewer", action="store_true")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    sim = lvi_slam.sim.Simulator(args.scenario, seed=args.seed, duration=args.duration)
    print(f"{sim.name}: {sim.description}")
    t0 = time.perf_counter()
    chunks = []
    if lvi_slam.HAVE_SLAM:
        cfg = lvi_slam.LviSlamConfig()
        lio = cfg.lio
        lio.T_imu_lidar = sim.T_imu_lidar
        cfg.lio = lio
        cfg.threaded = False  # deterministic
        slam = lvi_slam.LviSlam(cfg)
        for i, (kind, ev) in enumerate(sim):
            if kind == "imu":
                slam.add_imu(ev["stamp"], ev["gyro"], ev["acc"])
            elif kind == "lidar":
                slam.add_lidar(ev["stamp"], ev["xyz"], time=ev["time"], intensity=ev["intensity"])
                if ev["index"] % 50 == 0:
                    print(f"\r{100 * sim.progress:5.1f} %", end="", file=sys.stderr, flush=True)
        slam.flush()
        stamps, est = slam.trajectory()
        world_map = slam.global_map(args.map_voxel)
    else:
        cfg = lvi_slam.LioConfig()
        cfg.T_imu_lidar = sim.T_imu_lidar
        odo = lvi_slam.LioOdometry(cfg)
        stamps, est = [], []
        T_imu_lidar = sim.T_imu_lidar
        for kind, ev in sim:
            if kind == "imu":
                odo.add_imu(ev["stamp"], ev["gyro"], ev["acc"])
            elif kind == "lidar":
                f = odo.add_lidar(ev["stamp"], ev["xyz"], time=ev["time"], intensity=ev["intensity"])
                stamps.append(f["stamp_end"])
                est.append(f["T_world_imu"])
                if ev["index"] % 5 == 0:  # every 5th sweep, placed at the sweep-end pose
                    T = f["T_world_imu"] @ T_imu_lidar
                    pts = voxel_downsample(ev["xyz"].astype(np.float64), args.map_voxel)
                    chunks.append(pts @ T[:3, :3].T + T[:3, 3])
        stamps, est = np.array(stamps), np.array(est)
        world_map = voxel_downsample(np.concatenate(chunks), args.map_voxel).astype(np.float32)
    print(f"\rprocessed {len(stamps)} sweeps in {time.perf_counter() - t0:.1f} s", file=sys.stderr)

    gt = sim.T_world_imu(stamps)  # the scenario's LiDAR has no time offset: stamps are true times
    ate = lvi_slam.eval.ate(gt, est, "se3")
    length = float(np.sum(np.linalg.norm(np.diff(gt[:, :3, 3], axis=0), axis=1)))
    print(f"ATE RMSE {ate['translation_m']['rmse']:.3f} m over {length:.0f} m "
          f"({100 * ate['translation_m']['rmse'] / max(length, 1e-9):.3f} %), {len(stamps)} poses")

    # Everything in the ground truth's frame: the estimate aligned (SE(3)), the map with it.
    R, t = ate["R_gt_est"], ate["t_gt_est"]
    est_aligned = est.copy()
    est_aligned[:, :3, :3] = R @ est[:, :3, :3]
    est_aligned[:, :3, 3] = est[:, :3, 3] @ R.T + t
    world_map = (world_map.astype(np.float64) @ R.T + t).astype(np.float32)
    lvi_slam.io.write_tum_trajectory(os.path.join(args.out, "trajectory_tum.txt"), stamps, est_aligned)
    lvi_slam.io.write_tum_trajectory(os.path.join(args.out, "groundtruth_tum.txt"), stamps, gt)
    lvi_slam.io.write_ply(os.path.join(args.out, "map.ply"), world_map)
    print(f"map: {world_map.shape[0]} points → {os.path.join(args.out, 'map.ply')}")
    if not args.no_viewer:
        page = os.path.join(args.out, f"{sim.name}.html")
        try:
            r = lvi_slam.viewer.write_html(page, world_map, trajectory=est_aligned, ground_truth=gt,
                                           title=f"lvi_slam · {sim.name} · ATE {ate['translation_m']['rmse']:.2f} m")
            print(f"viewer: {page} ({r['bytes'] / 1e6:.2f} MB, {r['map_points']} map points)")
        except lvi_slam.Error as e:
            print(f"viewer not written: {e}", file=sys.stderr)


if __name__ == "__main__":
    main()
