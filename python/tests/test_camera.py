"""Camera, Camera.load, Pose and SimulatedCamera."""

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


ROS_YAML = """\
image_width: 640
image_height: 480
camera_name: test_cam
camera_matrix:
  rows: 3
  cols: 3
  data: [700.0, 0.0, 320.0, 0.0, 701.0, 240.0, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.1, 0.01, 0.0, 0.0, 0.0]
"""

VISP_XML = """<?xml version="1.0"?>
<root>
  <camera>
    <name>Camera</name>
    <image_width>640</image_width>
    <image_height>480</image_height>
    <model>
      <type>perspectiveProjWithoutDistortion</type>
      <px>600</px>
      <py>601</py>
      <u0>319.5</u0>
      <v0>239.5</v0>
    </model>
  </camera>
</root>
"""


def test_load_ros_yaml_and_visp_xml(tmp_path):
    ros = tmp_path / "camera_info.yaml"
    ros.write_text(ROS_YAML)
    camera = ts.Camera.load(ros)
    assert (camera.fx, camera.fy, camera.cx, camera.cy) == (700.0, 701.0, 320.0, 240.0)
    assert camera.name == "test_cam"
    assert camera.distortion["model"] == "plumb_bob"
    visp = tmp_path / "camera.xml"
    visp.write_text(VISP_XML)
    camera = ts.Camera.load(str(visp))
    assert (camera.fx, camera.fy, camera.cx, camera.cy) == (600.0, 601.0, 319.5, 239.5)
    assert camera.distortion is None


def test_load_errors_name_the_file_and_the_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(ROS_YAML.replace("data: [700.0, 0.0", "data: [700.0, 3.0"))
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
