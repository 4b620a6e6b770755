"""Readers and writers on small generated files, the metrics on known trajectories."""
import math

import numpy as np
import pytest


def poses_on_a_line(n, step=1.0, yaw_rate=0.0):
    out = np.zeros((n, 4, 4))
    for i in range(n):
        c, s = math.cos(yaw_rate * i), math.sin(yaw_rate * i)
        out[i] = np.array([[c, -s, 0, step * i], [s, c, 0, 0.1 * i], [0, 0, 1, 0.5], [0, 0, 0, 1]])
    return out


def test_ply_and_pcd_round_trip(lvi, tmp_path):
    rng = np.random.default_rng(1)
    xyz = rng.uniform(-20, 20, (500, 3)).astype(np.float32)
    inten = rng.uniform(0, 255, 500).astype(np.float32)
    t = np.linspace(0, 0.1, 500, dtype=np.float32)
    ring = (np.arange(500) % 16).astype(np.float32)
    for name, write, read in [("c.ply", lvi.io.write_ply, lvi.io.read_ply), ("c.pcd", lvi.io.write_pcd, lvi.io.read_pcd)]:
        path = str(tmp_path / name)
        write(path, xyz, intensity=inten, time=t, ring=ring, stamp=12.5)
        c = read(path)
        np.testing.assert_array_equal(c["xyz"], xyz)
        np.testing.assert_array_equal(c["intensity"], inten)
        np.testing.assert_array_equal(c["time"], t)
        np.testing.assert_array_equal(c["ring"], ring.astype(np.uint16))
        assert c["stamp"] == pytest.approx(12.5)


def test_trajectory_files_round_trip(lvi, tmp_path):
    poses = poses_on_a_line(20, yaw_rate=0.05)
    stamps = 100.0 + 0.1 * np.arange(20)
    lvi.io.write_tum_trajectory(str(tmp_path / "t.txt"), stamps, poses)
    s2, p2 = lvi.io.read_tum_trajectory(str(tmp_path / "t.txt"))
    np.testing.assert_allclose(s2, stamps)
    np.testing.assert_allclose(p2, poses, atol=1e-12)
    lvi.io.write_kitti_poses(str(tmp_path / "k.txt"), poses)
    np.testing.assert_allclose(lvi.io.read_kitti_poses(str(tmp_path / "k.txt")), poses, atol=1e-8)


def test_ate_rpe_and_kitti_errors(lvi):
    gt = poses_on_a_line(300, step=1.0)
    # Identical trajectories: zero error.
    assert lvi.eval.ate(gt, gt, "se3")["translation_m"]["rmse"] == pytest.approx(0.0, abs=1e-9)
    # A constant offset is removed by SE(3) alignment but not without it.
    shifted = gt.copy()
    shifted[:, :3, 3] += [3.0, -1.0, 2.0]
    assert lvi.eval.ate(gt, shifted, "none")["translation_m"]["rmse"] == pytest.approx(math.sqrt(14.0))
    assert lvi.eval.ate(gt, shifted, "se3")["translation_m"]["rmse"] == pytest.approx(0.0, abs=1e-6)
    # A 1 % scale error: RPE of 1-frame pairs is 1 % of the 1.005 m step; KITTI t_err is 1 %.
    scaled = gt.copy()
    scaled[:, :3, 3] *= 1.01
    rpe = lvi.eval.rpe(gt, scaled, delta=1, unit="frames")
    assert rpe["translation_m"]["mean"] == pytest.approx(0.01 * math.hypot(1.0, 0.1), rel=1e-6)
    k = lvi.eval.kitti_segment_errors(gt, scaled)
    assert k["segment_count"] > 0
    assert k["t_err_percent"] == pytest.approx(1.0, rel=2e-2)


def test_associate_by_time(lvi):
    gt = poses_on_a_line(50)
    est = gt[::2]
    g, e, stamps = lvi.eval.associate_by_time(np.arange(50) * 0.1, gt, np.arange(25) * 0.2, est, max_dt=0.01)
    assert g.shape == e.shape == (25, 4, 4)
    np.testing.assert_allclose(g, e)


def test_viewer_page_from_python(lvi, tmp_path):
    template = tmp_path / "template.html"
    template.write_text('<script id="lvi-scene" type="application/json">__LVI_SCENE__</script>')
    rng = np.random.default_rng(2)
    xyz = rng.uniform(-50, 50, (20000, 3)).astype(np.float32)
    traj = poses_on_a_line(30)
    out = tmp_path / "page.html"
    r = lvi.viewer.write_html(str(out), xyz, trajectory=traj, ground_truth=traj[:, :3, 3], loops=[(0, 29)],
                              max_points=5000, template_path=str(template))
    assert r["map_points"] <= 5000 and r["input_points"] == 20000
    assert out.stat().st_size == r["bytes"]
    assert '"loops":{"count":2' in out.read_text()
