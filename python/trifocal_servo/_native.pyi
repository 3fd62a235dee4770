"""Type stubs of trifocal_servo._native (the Rust extension); see the package docstring."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
ScenarioLike = Union["Scenario", str, "os.PathLike[str]"]

class Camera:
    """A pinhole camera with its image size and lens distortion.

    ``distortion``: None, ``{"model": "plumb_bob", "coefficients": [k1, k2, p1, p2, k3]}`` or
    ``{"model": "visp", "kud": ..., "kdu": ...}``.
    """

    def __init__(
        self,
        fx: float,
        fy: float,
        cx: float,
        cy: float,
        width: int,
        height: int,
        distortion: Optional[Dict[str, Any]] = None,
    ) -> None: ...
    @staticmethod
    def load(path: Union[str, "os.PathLike[str]"]) -> "Camera":
        """Reads a ROS camera_info YAML, OpenCV FileStorage YAML or ViSP XML file."""
    @property
    def fx(self) -> float: ...
    @property
    def fy(self) -> float: ...
    @property
    def cx(self) -> float: ...
    @property
    def cy(self) -> float: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def name(self) -> Optional[str]: ...
    @property
    def distortion(self) -> Optional[Dict[str, Any]]: ...
    @property
    def K(self) -> FloatArray:
        """The calibration matrix (3, 3) of eq. (2)."""
    def normalize(self, pixels: ArrayLike) -> FloatArray:
        """Normalized coordinates (N, 3) of measured pixels (N, 2), distortion removed."""
    def project(self, points: ArrayLike) -> FloatArray:
        """Pixels (N, 2) of camera-frame points (N, 3); NaN rows behind the camera."""

class Pose:
    """A rigid transformation a_from_b: X_a = R X_b + t, R = exp([thetau]x) (t in m, thetau in rad)."""

    def __init__(self, t: Optional[ArrayLike] = None, thetau: Optional[ArrayLike] = None) -> None: ...
    @staticmethod
    def from_matrix(m: ArrayLike) -> "Pose":
        """From a 4x4 homogeneous matrix."""
    @staticmethod
    def identity() -> "Pose": ...
    @staticmethod
    def exp(v: ArrayLike, w: ArrayLike, dt: float) -> "Pose":
        """exp(dt [v; w]): the motion of a frame moving with the twist [v; w] (its own frame)."""
    @property
    def t(self) -> FloatArray: ...
    @property
    def thetau(self) -> FloatArray: ...
    @property
    def R(self) -> FloatArray: ...
    @property
    def matrix(self) -> FloatArray: ...
    def inverse(self) -> "Pose": ...
    def transform(self, points: ArrayLike) -> FloatArray:
        """Points (N, 3), or one point (3,), of frame b in frame a."""
    def distance_to(self, other: "Pose") -> Tuple[float, float]:
        """(distance between the origins in m, rotation angle between the frames in rad)."""
    def __matmul__(self, other: "Pose") -> "Pose": ...

class SimulatedCamera:
    """The simulator's free-flying camera: d_M_c <- d_M_c exp(dt [v; w]), as `simulate` moves it."""

    pose: Pose
    def __init__(self, camera: Camera, points: ArrayLike, pose: Optional[Pose] = None) -> None: ...
    def pixels(self) -> FloatArray:
        """True pixels (N, 2) from the current pose; NaN rows behind the camera."""
    def in_image(self) -> npt.NDArray[np.bool_]: ...
    def depths(self) -> FloatArray: ...
    def apply(self, v: ArrayLike, w: ArrayLike, dt: float) -> None:
        """Moves the camera for dt seconds with the twist [v; w] (camera frame)."""

class Scenario:
    """A validated scenario: a file or a built-in name ("general-motion", ...)."""

    def __init__(self, path_or_name: Union[str, "os.PathLike[str]"]) -> None: ...
    @staticmethod
    def builtins() -> List[str]: ...
    @staticmethod
    def from_toml(text: str, file: str = "<string>") -> "Scenario": ...
    @staticmethod
    def builtin_text(name: str) -> Optional[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def camera(self) -> Camera: ...
    @property
    def points(self) -> FloatArray: ...
    @property
    def initial(self) -> Pose: ...
    @property
    def dt(self) -> float: ...
    @property
    def max_iterations(self) -> int: ...
    @property
    def stop_on_leave(self) -> bool: ...
    @property
    def noise_px(self) -> float: ...
    @property
    def seed(self) -> int: ...
    def params(self, method: str = "trifocal") -> Dict[str, Any]:
        """The scenario's table of one method, every default filled in."""
    def initial_pixels(self) -> FloatArray: ...
    def desired_pixels(self) -> FloatArray: ...
    def simulated_camera(self) -> SimulatedCamera: ...

class Simulation:
    """One run: summary (summary.json), trajectory (trajectory.csv as numpy, NaN = empty cell)."""

    @property
    def summary(self) -> Dict[str, Any]: ...
    @property
    def trajectory(self) -> FloatArray: ...
    @property
    def columns(self) -> List[str]: ...
    @property
    def desired_pixels(self) -> FloatArray: ...
    @property
    def task_errors(self) -> List[List[float]]: ...
    def __getitem__(self, column: str) -> FloatArray: ...

class Step:
    """What to command after one image: v, w (m/s, rad/s, current camera frame), status, ..."""

    @property
    def v(self) -> FloatArray: ...
    @property
    def w(self) -> FloatArray: ...
    @property
    def twist(self) -> FloatArray: ...
    @property
    def error_norm(self) -> Optional[float]: ...
    @property
    def status(self) -> str:
        """"running", "converged" (zero twist) or "failed" (zero twist, see reason)."""
    @property
    def reason(self) -> Optional[str]: ...
    @property
    def mismatched(self) -> List[int]: ...
    @property
    def warning(self) -> Optional[str]: ...
    @property
    def converged(self) -> bool: ...

class LiveSession:
    """A live servoing session: pixels in each frame, the twist to command out.

    initial, desired: pixels (N, 2). params: the method's table (robust on by default, as in
    `trifocal-servo serve`). step(points, dt): NaN rows are lost points.
    """

    def __init__(
        self,
        camera: Camera,
        initial: ArrayLike,
        desired: ArrayLike,
        method: str = "trifocal",
        params: Optional[Dict[str, Any]] = None,
        ids: Optional[Sequence[int]] = None,
        linear_limit: Optional[float] = None,
        angular_limit: Optional[float] = None,
        max_dt: Optional[float] = None,
    ) -> None: ...
    def step(self, points: ArrayLike, dt: float) -> Step: ...
    def step_by_id(self, ids: Sequence[int], points: ArrayLike, dt: float) -> Step: ...
    @property
    def method(self) -> str: ...
    @property
    def ids(self) -> List[int]: ...
    @property
    def warnings(self) -> List[str]: ...
    @property
    def notes(self) -> List[str]: ...
    def __len__(self) -> int: ...

class TrifocalTensor:
    """A trifocal tensor; array[j, k, l] is T(j+1) at row k, column l."""

    def __init__(self, array: ArrayLike) -> None: ...
    @staticmethod
    def from_poses(second_from_first: Pose, third_from_first: Pose) -> "TrifocalTensor":
        """Eq. (1)."""
    @staticmethod
    def estimate(m1: ArrayLike, m2: ArrayLike, m3: ArrayLike) -> "TrifocalTensor":
        """Eq. (3) from >= 7 triplets of normalized coordinates ((N, 2) or (N, 3))."""
    def transfer(self, m2: ArrayLike, m3: ArrayLike) -> FloatArray:
        """Eq. (16): first-view points (N, 3) from the second and third views; NaN if degenerate."""
    @property
    def array(self) -> FloatArray: ...
    def distance(self, other: "TrifocalTensor") -> float: ...
    def norm(self) -> float: ...

def estimate(m1: ArrayLike, m2: ArrayLike, m3: ArrayLike) -> TrifocalTensor:
    """Eq. (3): the same as TrifocalTensor.estimate."""

class BlobTracker:
    """Dark-blob tracker (vpDot2-like) on uint8 images (H, W) or (H, W, 3)."""

    def __init__(self, image: ArrayLike, seeds: ArrayLike, **params: Any) -> None: ...
    @staticmethod
    def detect(image: ArrayLike, **params: Any) -> "BlobTracker": ...
    def track(self, image: ArrayLike) -> FloatArray:
        """Pixels (N, 2) in the next image; NaN rows for lost blobs."""
    @property
    def positions(self) -> FloatArray: ...
    def __len__(self) -> int: ...

class CornerTracker:
    """Pyramidal Lucas-Kanade corner tracker on uint8 images."""

    def __init__(self, image: ArrayLike, points: ArrayLike, **params: Any) -> None: ...
    @staticmethod
    def detect(image: ArrayLike, **params: Any) -> "CornerTracker": ...
    def set_goal(self, image: ArrayLike, points: ArrayLike) -> None: ...
    def track(self, image: ArrayLike) -> FloatArray: ...
    @property
    def positions(self) -> FloatArray: ...
    @property
    def locked_to_goal(self) -> List[bool]: ...
    def __len__(self) -> int: ...

def detect_blobs(image: ArrayLike, **params: Any) -> FloatArray: ...
def shi_tomasi(image: ArrayLike, **params: Any) -> FloatArray: ...
def simulate(
    scenario: Optional[ScenarioLike] = None,
    method: str = "trifocal",
    noise_px: Optional[float] = None,
    seed: Optional[int] = None,
    images: Optional[str] = None,
) -> Simulation:
    """One run, as `trifocal-servo simulate`; images: None, "blobs" or "corners"."""

def compare(
    scenario: ScenarioLike,
    methods: Optional[Sequence[str]] = None,
    noise_px: Optional[float] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
) -> List[Dict[str, Any]]:
    """Several methods, as `trifocal-servo compare`: the entries of comparison.json."""

def study(
    kind: str,
    scenario: Optional[ScenarioLike] = None,
    methods: Optional[Sequence[str]] = None,
    seed: Optional[int] = None,
    runs: Optional[int] = None,
    samples: Optional[int] = None,
    noise_px: Optional[float] = None,
    noise_current_only: Optional[bool] = None,
    average_frames: Optional[int] = None,
    twist_filter: Optional[float] = None,
    iterations: Optional[int] = None,
    radius: Optional[float] = None,
    max_angle: Optional[float] = None,
    goal_m: Optional[float] = None,
    goal_deg: Optional[float] = None,
    divergence_m: Optional[float] = None,
    threads: Optional[int] = None,
    shard: Optional[str] = None,
) -> Dict[str, Any]:
    """A study, as `trifocal-servo study KIND`: the dict of study.json."""

def methods() -> List[str]:
    """The control laws of the registry."""
