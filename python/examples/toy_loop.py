"""A closed loop with a toy camera: the trifocal law servoes a simulated camera to its goal.

    python examples/toy_loop.py
"""

import numpy as np

import trifocal_servo as ts

camera = ts.Camera(fx=700, fy=700, cx=320, cy=240, width=640, height=480)
# nine points of a non-planar target, in the desired camera frame (metres)
grid = np.array([[x, y] for y in (-0.15, 0.0, 0.15) for x in (-0.15, 0.0, 0.15)])
points = np.column_stack([grid, [0.9, 1.05, 0.75, 1.05, 0.75, 0.9, 0.75, 0.9, 1.05]])
goal = ts.SimulatedCamera(camera, points)  # the camera at the desired pose
robot = ts.SimulatedCamera(camera, points, ts.Pose(t=[0.1, -0.2, -0.1], thetau=[0.2, -0.1, 0.3]))

session = ts.LiveSession(camera, robot.pixels(), goal.pixels())
dt = 0.033
for k in range(1500):
    step = session.step(robot.pixels(), dt)  # your tracker's pixels, NaN rows if lost
    if step.status != "running":
        break
    robot.apply(step.v, step.w, dt)  # your robot's velocity command

distance, angle = robot.pose.distance_to(ts.Pose.identity())
print(f"{step.status} after {k} steps: {distance * 1000:.4f} mm, {np.degrees(angle):.5f} deg")
