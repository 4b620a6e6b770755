"""A simulator scenario run end to end from Python: events → odometry / facade → ATE."""
import numpy as np
import pytest

# parking, 12 s (~40 m): the C++ runs reach ~0.08 m ATE on the whole 26 s lap (docs/lio.md);
# the bound leaves room for the shorter, less constrained start.
ATE_BOUND_M = 0.3
DURATION_S = 12.0


def run_lio(lvi, sim):
    cfg = lvi.LioConfig()
    cfg.T_imu_lidar = sim.T_imu_lidar
    odo = lvi.LioOdometry(cfg)
    stamps, est = [], []
    for kind, ev in sim:
        if kind == "imu":
            odo.add_imu(ev["stamp"], ev["gyro"], ev["acc"])
        elif kind == "lidar":
            frame = odo.add_lidar(ev["stamp"], ev["xyz"], time=ev["time"], intensity=ev["intensity"])
            stamps.append(frame["stamp_end"])
            est.append(frame["T_world_imu"])
    return np.array(stamps), np.array(est), odo


def test_lio_on_parking_meets_the_ate_bound(lvi):
    sim = lvi.sim.Simulator("parking", seed=1, duration=DURATION_S)
    stamps, est, odo = run_lio(lvi, sim)
    assert len(stamps) > 0.8 * DURATION_S * 10  # 10 Hz sweeps
    assert odo.initialized
    gt = sim.T_world_imu(stamps)  # the LiDAR has no time offset here: stamps are true times
    assert gt.shape == est.shape == (len(stamps), 4, 4)
    ate = lvi.eval.ate(gt, est, "se3")
    print(f"LioOdometry parking {DURATION_S} s: ATE RMSE {ate['translation_m']['rmse']:.4f} m "
          f"over {ate['translation_m']['count']} poses")
    assert ate["translation_m"]["rmse"] < ATE_BOUND_M
    # The map is real: thousands of points near the trajectory.
    m = odo.map_points()
    assert m.shape[1] == 3 and m.shape[0] > 1000
    assert np.all(np.isfinite(m))


def test_facade_on_parking_meets_the_ate_bound(lvi):
    if not lvi.HAVE_SLAM:
        pytest.skip("lvi::slam was not built: LviSlam is not bound")
    sim = lvi.sim.Simulator("parking", seed=1, duration=DURATION_S)
    cfg = lvi.LviSlamConfig()
    lio = cfg.lio
    lio.T_imu_lidar = sim.T_imu_lidar
    cfg.lio = lio
    cfg.threaded = False
    slam = lvi.LviSlam(cfg)
    for kind, ev in sim:
        if kind == "imu":
            slam.add_imu(ev["stamp"], ev["gyro"], ev["acc"])
        elif kind == "lidar":
            slam.add_lidar(ev["stamp"], ev["xyz"], time=ev["time"], intensity=ev["intensity"])
    slam.flush()
    stamps, est = slam.trajectory()
    assert len(stamps) > 0.8 * DURATION_S * 10
    ate = lvi.eval.ate(sim.T_world_imu(stamps), est, "se3")
    print(f"LviSlam parking {DURATION_S} s: ATE RMSE {ate['translation_m']['rmse']:.4f} m")
    assert ate["translation_m"]["rmse"] < ATE_BOUND_M
    counters = slam.counters()
    assert counters["sweeps"] == len(stamps)
    assert counters["keyframes"] > 0
    gmap = slam.global_map(0.5)
    assert gmap.dtype == np.float32 and gmap.shape[0] > 1000
    state = slam.current_state()
    assert state["T_world_imu"].shape == (4, 4)


def test_simulator_run_collects_arrays_with_ground_truth(lvi):
    sim = lvi.sim.Simulator("parking", seed=3, duration=1.0)
    data = sim.run()
    imu = data["imu"]
    n = imu["stamp"].shape[0]
    assert n == pytest.approx(sim.imu_rate_hz * 1.0, abs=2)
    assert imu["gyro"].shape == (n, 3) and imu["acc"].shape == (n, 3) and imu["T_world_imu"].shape == (n, 4, 4)
    assert np.all(np.diff(imu["stamp"]) > 0)
    # Specific force at rest-ish motion is about g in magnitude.
    assert 5.0 < np.median(np.linalg.norm(imu["acc"], axis=1)) < 15.0
    assert len(data["lidar"]) >= 9
    sweep = data["lidar"][0]
    assert sweep["xyz"].dtype == np.float32 and sweep["xyz"].shape[1] == 3 and sweep["xyz"].shape[0] > 1000
    assert sweep["time"].min() >= 0.0 and sweep["time"].max() <= 0.11
    # The ground truth of the sweep is the scenario's trajectory at its true time.
    np.testing.assert_allclose(sweep["truth"]["T_world_imu"], sim.T_world_imu(sweep["truth"]["t_true"]), atol=1e-9)


def test_simulator_is_deterministic(lvi):
    a = lvi.sim.Simulator("parking", seed=5, duration=0.3).run()
    b = lvi.sim.Simulator("parking", seed=5, duration=0.3).run()
    np.testing.assert_array_equal(a["imu"]["acc"], b["imu"]["acc"])
    np.testing.assert_array_equal(a["lidar"][0]["xyz"], b["lidar"][0]["xyz"])
