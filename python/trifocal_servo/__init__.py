"""trifocal-servo: 6-DOF visual servoing of an eye-in-hand camera with the trifocal tensor.

The controller of Zhang, Chaumette and Chen ("Trifocal tensor-based 6-DOF visual servoing",
IJRR 2019) and the methods it is compared with, the simulator, the paper's studies and the
trackers, from the Rust library trifocal-servo; numpy arrays in and out.

- Live servoing of a real robot: ``LiveSession(camera, initial, desired)``, then
  ``session.step(points, dt)`` per image -> ``Step`` (twist ``v``, ``w``, ``status``).
- Simulation: ``simulate("general-motion")`` -> ``Simulation`` (``summary``, ``trajectory``);
  ``compare(...)``, ``study(kind, ...)`` -> the dicts of comparison.json and study.json;
  ``Scenario``, ``SimulatedCamera``, ``Pose`` for loops of your own.
- Geometry: ``Camera`` (``Camera.load`` reads ROS/OpenCV YAML and ViSP XML calibration files),
  ``TrifocalTensor`` (eq. 1, 3, 16).
- Images: ``BlobTracker``, ``CornerTracker``, ``detect_blobs``, ``shi_tomasi`` on uint8 arrays.

Twists are in the current camera frame (x right, y down, z along the optical axis), [v; w] in
m/s and rad/s. Bad input raises ValueError with a one-line message.
"""

from ._native import (
    BlobTracker,
    Camera,
    CornerTracker,
    LiveSession,
    Pose,
    Scenario,
    SimulatedCamera,
    Simulation,
    Step,
    TrifocalTensor,
    __version__,
    compare,
    detect_blobs,
    estimate,
    methods,
    shi_tomasi,
    simulate,
    study,
)

__all__ = [
    "BlobTracker",
    "Camera",
    "CornerTracker",
    "LiveSession",
    "Pose",
    "Scenario",
    "SimulatedCamera",
    "Simulation",
    "Step",
    "TrifocalTensor",
    "__version__",
    "compare",
    "detect_blobs",
    "estimate",
    "methods",
    "shi_tomasi",
    "simulate",
    "study",
]
