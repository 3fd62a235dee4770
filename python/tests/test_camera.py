"""Camera, Camera.load, Pose and SimulatedCamera."""

from pathlib import Path

import numpy as np
import pytest

import trifocal_servo as ts


def test_positional_and_keyword_construction():
    a = ts.Camera(700.0, 700.0, 320.0, 240.0, 640, 480)
    b = ts.Camera(fx=700.0, fy=700.0, cx=320.0, cy=240.0, width=640, height=480)
    assert a == b
    assert (a.fx, a.cy, a.width, a.height) == (700.0, 240.0, 640, 480)
    np.testing.assert_array_equal(a.K, [[700, 0, 320], [0, 700, 240], [0, 0, 1]])
    assert a.distortion is None
    assert "Camera(fx=700" in repr(a)


def test_bad_intrinsics_are_one_line_value_errors():
    with pytest.raises(ValueError, match=r"^fx: must be in \(0, 1000000\] \(got 0\)$"):
        ts.Camera(0.0, 700.0, 320.0, 240.0, 640, 480)
    with pytest.raises(ValueError, match=r"^cy: must be in \[-1000000, 1000000\] \(got NaN\)$"):
        ts.Camera(700.0, 700.0, 320.0, float("nan"), 640, 480)
    with pytest.raises(ValueError, match=r"^width: must be in \[1, 16384\]"):
        ts.Camera(700.0, 700.0, 320.0, 240.0, 0, 480)
    with pytest.raises(ValueError, match=r"plumb_bob needs 5 numbers \[k1, k2, p1, p2, k3\] \(got 1\)"):
        ts.Camera(700, 700, 320, 240, 640, 480, {"model": "plumb_bob", "coefficients": [0.1]})
    with pytest.raises(ValueError, match="unknown model"):
        ts.Camera(700, 700, 320, 240, 640, 480, {"model": "fisheye"})


def test_project_and_normalize_invert_each_other_with_distortion():
    d = {"model": "plumb_bob", "coefficients": [-0.2, 0.05, 0.001, -0.001, 0.0]}
    camera = ts.Camera(700.0, 700.0, 320.0, 240.0, 640, 480, distortion=d)
    assert camera.distortion == d
    points = np.array([[0.1, -0.05, 1.0], [-0.2, 0.1, 2.0], [0.0, 0.0, -1.0]])
    pixels = camera.project(points)
    assert np.all(np.isnan(pixels[2]))
    m = camera.normalize(pixels[:2])
    np.testing.assert_allclose(m, points[:2] / points[:2, 2:], atol=1e-9)


# The calibration files the Rust readers are tested on.
FIXTURES = Path(__file__).resolve().parents[2] / "crates/geometry/src/io/fixtures"
ROS_YAML = (FIXTURES / "camera_info.yaml").read_text()
VISP_XML = (FIXTURES / "visp_camera.xml").read_text()


def test_load_ros_yaml_and_visp_xml(tmp_path):
    ros = tmp_path / "camera_info.yaml"
    ros.write_text(ROS_YAML)
    camera = ts.Camera.load(ros)
    assert (camera.fx, camera.fy, camera.cx, camera.cy) == (700.5, 702.0, 321.25, 239.5)
    assert camera.name == "narrow_stereo"
    assert camera.distortion["model"] == "plumb_bob"
    visp = tmp_path / "camera.xml"
    visp.write_text(VISP_XML)
    camera = ts.Camera.load(str(visp))
    # the distorted model is preferred
    assert (camera.fx, camera.fy, camera.cx, camera.cy) == (590.0, 591.0, 321.0, 241.0)
    assert camera.distortion["model"] == "visp"


def test_load_errors_name_the_file_and_the_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(ROS_YAML.replace("data: [700.5, 0, 321.25", "data: [700.5, 3, 321.25"))
    with pytest.raises(ValueError) as e:
        ts.Camera.load(bad)
    assert str(e.value).startswith(f"{bad}: camera_matrix.data: ")
    with pytest.raises(ValueError, match="missing.yaml"):
        ts.Camera.load(tmp_path / "missing.yaml")


def test_pose_composition_and_exp():
    a = ts.Pose(t=[0.1, 0.2, 0.3], thetau=[0.0, 0.0, np.pi / 2])
    np.testing.assert_allclose(a.R, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    identity = a @ a.inverse()
    np.testing.assert_allclose(identity.matrix, np.eye(4), atol=1e-15)
    np.testing.assert_allclose(ts.Pose.from_matrix(a.matrix).thetau, a.thetau, atol=1e-15)
    np.testing.assert_allclose(a.transform([1.0, 0.0, 0.0]), [0.1, 1.2, 0.3], atol=1e-15)
    moved = ts.Pose.exp([0.1, 0.0, 0.0], [0.0, 0.0, 0.0], 2.0)
    np.testing.assert_allclose(moved.t, [0.2, 0.0, 0.0])
    with pytest.raises(ValueError, match="finite"):
        ts.Pose(t=[np.nan, 0, 0])


def test_simulated_camera_moves_as_simulate_does():
    scenario = ts.Scenario("pure-translation")
    camera = scenario.simulated_camera()
    np.testing.assert_allclose(camera.pixels(), scenario.initial_pixels())
    assert camera.in_image().all() and (camera.depths() > 0).all()
    run = ts.simulate(scenario)
    row = run.trajectory[0]
    camera.apply(row[8:11], row[11:14], scenario.dt)
    np.testing.assert_allclose(camera.pose.t, run.trajectory[1, 2:5], rtol=1e-12, atol=1e-15)
