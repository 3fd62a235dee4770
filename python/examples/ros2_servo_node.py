"""A ROS 2 node that servoes an eye-in-hand camera with trifocal_servo.

Subscribes to
  - ``camera_info`` (sensor_msgs/CameraInfo): the intrinsics and the plumb_bob distortion;
  - ``tracked_points`` (geometry_msgs/PolygonStamped): the tracker's pixels, one Point32 (x=u,
    y=v) per point in a fixed order, NaN for a point lost; the first message is the initial
    image;
and publishes ``cmd_twist`` (geometry_msgs/TwistStamped): the camera twist [v; w] in the camera
frame (x right, y down, z forward), zero once converged, on a failed step or a bad frame.

The desired pixels are the parameter ``desired`` (a flat list u0, v0, u1, v1, ...). Run with

    ros2 run <your package> ros2_servo_node --ros-args -p desired:="[...]"

All the logic is in :class:`ServoLogic`, a plain class that knows nothing of ROS (it reads only
the message fields): ``tests/test_examples.py`` drives it with stand-in messages. ROS 2 itself is
not installable in this project's CI (no Debian package of rclpy here), so the ``rclpy`` part
below is not run by the tests.
"""

import numpy as np

import trifocal_servo as ts


def camera_from_info(msg):
    """A Camera from a sensor_msgs/CameraInfo (fields k, d, distortion_model, width, height)."""
    k = list(msg.k)
    distortion = None
    if msg.distortion_model in ("plumb_bob", "rational_polynomial") and any(msg.d):
        if msg.distortion_model != "plumb_bob" or len(msg.d) != 5:
            raise ValueError(f"camera_info: distortion model {msg.distortion_model!r} "
                             f"with {len(msg.d)} coefficients is not supported (plumb_bob: 5)")
        distortion = {"model": "plumb_bob", "coefficients": list(msg.d)}
    return ts.Camera(k[0], k[4], k[2], k[5], msg.width, msg.height, distortion=distortion)


def pixels_from_polygon(msg):
    """The (N, 2) pixels of a geometry_msgs/PolygonStamped (Point32 x=u, y=v; NaN = lost)."""
    return np.array([[p.x, p.y] for p in msg.polygon.points], dtype=np.float64).reshape(-1, 2)


def seconds(stamp):
    """A builtin_interfaces/Time as seconds."""
    return stamp.sec + 1e-9 * stamp.nanosec


class ServoLogic:
    """The node's logic: messages in, the twist to publish out (a tuple (v, w) of numpy (3,)).

    desired: the (N, 2) desired pixels; method, params: as ``trifocal_servo.LiveSession``.
    """

    def __init__(self, desired, method="trifocal", params=None, max_dt=0.5):
        self.desired = np.asarray(desired, dtype=np.float64).reshape(-1, 2)
        self.method, self.params, self.max_dt = method, params, max_dt
        self.camera = None
        self.session = None
        self.last_stamp = None
        self.status = "waiting for camera_info"
        self.log = []

    def on_camera_info(self, msg):
        if self.camera is None:
            self.camera = camera_from_info(msg)
            self.status = "waiting for the first tracked_points"

    def on_points(self, msg):
        """The twist to publish for this image (zero while not servoing)."""
        zero = (np.zeros(3), np.zeros(3))
        if self.camera is None or self.status in ("converged", "failed"):
            return zero
        pixels, stamp = pixels_from_polygon(msg), seconds(msg.header.stamp)
        try:
            if self.session is None:
                self.session = ts.LiveSession(self.camera, pixels, self.desired,
                                              method=self.method, params=self.params,
                                              max_dt=self.max_dt)
                self.log.extend(f"warning: {w}" for w in self.session.warnings)
                self.status = "running"
                dt = 0.0
            else:
                dt = stamp - self.last_stamp
            self.last_stamp = stamp
            step = self.session.step(pixels, dt)
        except ValueError as e:  # a bad frame or set-up: one line; stop the robot
            self.log.append(f"error: {e}")
            return zero
        if step.warning:
            self.log.append(f"warning: {step.warning}")
        if step.status != "running":
            self.status = step.status
            self.log.append(step.status + (f": {step.reason}" if step.reason else ""))
        return step.v, step.w


def main():  # pragma: no cover - needs ROS 2
    import rclpy
    from geometry_msgs.msg import PolygonStamped, TwistStamped
    from rclpy.node import Node
    from sensor_msgs.msg import CameraInfo

    class ServoNode(Node):
        def __init__(self):
            super().__init__("trifocal_servo")
            desired = self.declare_parameter("desired", [0.0]).value
            self.logic = ServoLogic(desired, method=self.declare_parameter("method", "trifocal").value)
            self.publisher = self.create_publisher(TwistStamped, "cmd_twist", 10)
            self.create_subscription(CameraInfo, "camera_info", self.logic.on_camera_info, 1)
            self.create_subscription(PolygonStamped, "tracked_points", self.on_points, 10)

        def on_points(self, msg):
            v, w = self.logic.on_points(msg)
            for line in self.logic.log:
                self.get_logger().info(line)
            self.logic.log.clear()
            out = TwistStamped()
            out.header = msg.header
            (out.twist.linear.x, out.twist.linear.y, out.twist.linear.z) = map(float, v)
            (out.twist.angular.x, out.twist.angular.y, out.twist.angular.z) = map(float, w)
            self.publisher.publish(out)

    rclpy.init()
    node = ServoNode()
    try:
        rclpy.spin(node)
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    main()
