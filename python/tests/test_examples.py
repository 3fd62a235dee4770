"""The examples run: the toy loop converges, the study is plotted, the ROS 2 node's logic servoes
a simulated camera through stand-in messages (ROS itself is not installed here)."""

import runpy
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np

import trifocal_servo as ts

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_toy_loop_converges():
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / "toy_loop.py")], capture_output=True, text=True, check=True
    ).stdout
    assert out.startswith("converged after "), out
    millimetres = float(out.split(": ")[1].split(" mm")[0])
    assert millimetres < 0.1


def test_study_plot_writes_a_figure(tmp_path):
    png = tmp_path / "noise.png"
    run = subprocess.run(
        [sys.executable, str(EXAMPLES / "study_plot.py"), str(png), "2"],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    out = run.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "trifocal-eq3" in out and f"wrote {png}" in out


def stamp(t):
    return SimpleNamespace(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)))


def polygon(pixels, t):
    points = [SimpleNamespace(x=float(u), y=float(v), z=0.0) for u, v in pixels]
    return SimpleNamespace(header=SimpleNamespace(stamp=stamp(t)), polygon=SimpleNamespace(points=points))


def camera_info(camera):
    return SimpleNamespace(
        k=[camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0],
        d=[0.0] * 5,
        distortion_model="plumb_bob",
        width=camera.width,
        height=camera.height,
    )


def test_ros2_node_logic_servoes_without_ros():
    node = runpy.run_path(str(EXAMPLES / "ros2_servo_node.py"))
    scenario = ts.Scenario("general-motion")
    logic = node["ServoLogic"](scenario.desired_pixels().ravel().tolist())
    robot = scenario.simulated_camera()
    # no camera_info yet: a zero twist
    v, w = logic.on_points(polygon(robot.pixels(), 0.0))
    assert not v.any() and not w.any() and logic.session is None
    logic.on_camera_info(camera_info(scenario.camera))
    dt, t = scenario.dt, 0.0
    for _ in range(3000):
        pixels = robot.pixels()
        v, w = logic.on_points(polygon(pixels, t))
        if logic.status != "running":
            break
        robot.apply(v, w, dt)
        t += dt
    assert logic.status == "converged", logic.log
    distance, _ = robot.pose.distance_to(ts.Pose.identity())
    assert distance < 1e-3
    assert not v.any() and not w.any()


def test_ros2_node_logic_reports_a_bad_frame_and_stops_the_robot():
    node = runpy.run_path(str(EXAMPLES / "ros2_servo_node.py"))
    scenario = ts.Scenario("general-motion")
    logic = node["ServoLogic"](scenario.desired_pixels())
    logic.on_camera_info(camera_info(scenario.camera))
    logic.on_points(polygon(scenario.initial_pixels(), 0.0))
    v, w = logic.on_points(polygon(scenario.initial_pixels()[:4], 0.04))
    assert not v.any() and not w.any()
    assert logic.log[-1].startswith("error: ") and "\n" not in logic.log[-1]
    # distortion from CameraInfo
    info = camera_info(scenario.camera)
    info.d = [-0.1, 0.01, 0.0, 0.0, 0.0]
    assert node["camera_from_info"](info).distortion["coefficients"] == info.d
