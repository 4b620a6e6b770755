"""Bad input raises Python exceptions carrying the library's messages; nothing crashes."""
import numpy as np
import pytest


def test_error_hierarchy(lvi):
    assert issubclass(lvi.Error, RuntimeError)
    assert issubclass(lvi.InvalidArgumentError, lvi.Error) and issubclass(lvi.InvalidArgumentError, ValueError)
    assert issubclass(lvi.NotFoundError, lvi.Error) and issubclass(lvi.NotFoundError, FileNotFoundError)


def test_missing_files_name_the_path(lvi, tmp_path):
    missing = str(tmp_path / "nope.ply")
    with pytest.raises(lvi.Error, match="nope.ply"):
        lvi.io.read_ply(missing)
    with pytest.raises(lvi.Error, match="nope.txt"):
        lvi.io.read_tum_trajectory(str(tmp_path / "nope.txt"))
    with pytest.raises(lvi.Error):
        lvi.io.open_dataset("euroc", str(tmp_path / "no_dataset"))


def test_malformed_files_give_file_and_line(lvi, tmp_path):
    p = tmp_path / "bad.txt"
    p.write_text("0 0 0 0 0 0 0 1\n1 2 3\n")
    with pytest.raises(lvi.Error, match=r"ParseError: .*bad.txt:2"):
        lvi.io.read_tum_trajectory(str(p))
    q = tmp_path / "bad.ply"
    q.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n")
    with pytest.raises(lvi.Error):
        lvi.io.read_ply(str(q))
    with pytest.raises(lvi.InvalidArgumentError, match="unknown"):
        lvi.io.open_dataset("not-a-format", str(tmp_path))


def test_bad_arrays_raise_value_errors(lvi):
    with pytest.raises(ValueError, match=r"\(N, 4, 4\)"):
        lvi.eval.ate(np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="not a rotation"):
        lvi.eval.ate(np.zeros((3, 4, 4)), np.zeros((3, 4, 4)))
    eye = np.tile(np.eye(4), (3, 1, 1))
    with pytest.raises(lvi.Error):
        lvi.eval.ate(eye, eye[:2])  # mismatched lengths: the library's message
    with pytest.raises(ValueError, match="alignment"):
        lvi.eval.ate(eye, eye, "bogus")


def test_simulator_and_odometry_errors(lvi):
    with pytest.raises(lvi.Error, match="parking"):  # the message lists the known scenarios
        lvi.sim.Simulator("no_such_scenario")
    cfg = lvi.LioConfig()
    cfg.voxel_size = -1.0
    with pytest.raises(lvi.Error):
        lvi.LioOdometry(cfg)
    with pytest.raises(ValueError):
        cfg.mode = "sideways"
    odo = lvi.LioOdometry(lvi.LioConfig())
    with pytest.raises(ValueError):
        odo.add_lidar(0.0, np.zeros((10, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="one value per point"):
        odo.add_lidar(0.0, np.zeros((10, 3), dtype=np.float32), time=np.zeros(3, dtype=np.float32))
    # Non-finite IMU input is refused with the library's status, the process lives on.
    with pytest.raises(lvi.Error):
        odo.add_imu(float("nan"), [0, 0, 0], [0, 0, 9.81])


def test_viewer_errors(lvi, tmp_path):
    with pytest.raises(lvi.InvalidArgumentError, match="empty"):
        lvi.viewer.write_html(str(tmp_path / "x.html"), np.zeros((0, 3), dtype=np.float32))
    with pytest.raises(lvi.Error, match="missing_template.html"):
        lvi.viewer.write_html(str(tmp_path / "x.html"), np.ones((10, 3), dtype=np.float32),
                              template_path=str(tmp_path / "missing_template.html"))
    with pytest.raises(lvi.InvalidArgumentError, match="loop edge"):
        lvi.viewer.write_html(str(tmp_path / "x.html"), np.ones((10, 3), dtype=np.float32),
                              trajectory=np.zeros((2, 3)), loops=[(0, 5)],
                              template_path=str(tmp_path / "missing_template.html"))


def test_facade_errors(lvi):
    if not lvi.HAVE_SLAM:
        pytest.skip("LviSlam not bound")
    cfg = lvi.LviSlamConfig()
    cfg.keyframe_distance = -1.0
    with pytest.raises(lvi.Error):
        lvi.LviSlam(cfg)
    slam = lvi.LviSlam(lvi.LviSlamConfig())
    with pytest.raises(lvi.Error):
        slam.add_lidar(0.0, np.zeros((0, 3), dtype=np.float32))  # empty cloud
    with pytest.raises(lvi.Error):
        slam.add_imu(float("inf"), [0, 0, 0], [0, 0, 9.81])
    slam.shutdown()
