//! `Camera` (intrinsics, distortion, calibration files), `Pose` (SE(3) with θu) and
//! `SimulatedCamera` (the simulator's free-flying camera: project, move by a twist).

use crate::convert::{array3, fixed, pixel_array, rows, value_error, vec3, vec3s};
use geometry::{CalibratedCamera, Distortion, Twist};
use nalgebra::{Matrix3, Matrix4};
use numpy::{PyArray1, PyArray2, PyArrayMethods, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A pinhole camera with its image size and lens distortion.
///
/// Camera(fx, fy, cx, cy, width, height, distortion=None)
///
/// fx, fy: focal lengths and cx, cy: principal point (pixels); width, height: image size
/// (pixels). distortion: None, {"model": "plumb_bob", "coefficients": [k1, k2, p1, p2, k3]}
/// (OpenCV, ROS) or {"model": "visp", "kud": .., "kdu": ..}. Pixels given to a LiveSession are
/// as measured: the distortion is removed there. Camera.load(path) reads a ROS camera_info
/// YAML, OpenCV FileStorage YAML or ViSP XML calibration file.
#[pyclass(module = "trifocal_servo", frozen)]
#[derive(Clone)]
pub struct Camera {
    pub inner: CalibratedCamera,
}

#[pymethods]
impl Camera {
    #[new]
    #[pyo3(signature = (fx, fy, cx, cy, width, height, distortion=None))]
    fn new(
        fx: f64,
        fy: f64,
        cx: f64,
        cy: f64,
        width: u32,
        height: u32,
        distortion: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let distortion = match distortion {
            None => Distortion::None,
            Some(d) => distortion_from_dict(d)?,
        };
        let camera = geometry::Camera::new(fx, fy, cx, cy, width, height);
        let inner = CalibratedCamera::checked(camera, distortion).map_err(value_error)?;
        Ok(Camera { inner })
    }

    /// Reads a calibration file: ROS camera_info YAML (what camera_calibration writes), OpenCV
    /// FileStorage YAML, or a ViSP XML camera file. Errors name the file and the field.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Self> {
        let inner = CalibratedCamera::load(&path).map_err(value_error)?;
        Ok(Camera { inner })
    }

    #[getter]
    fn fx(&self) -> f64 {
        self.inner.camera.fx
    }
    #[getter]
    fn fy(&self) -> f64 {
        self.inner.camera.fy
    }
    #[getter]
    fn cx(&self) -> f64 {
        self.inner.camera.cx
    }
    #[getter]
    fn cy(&self) -> f64 {
        self.inner.camera.cy
    }
    #[getter]
    fn width(&self) -> u32 {
        self.inner.camera.width
    }
    #[getter]
    fn height(&self) -> u32 {
        self.inner.camera.height
    }
    /// The camera's name in its calibration file, if it has one.
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name.clone()
    }

    /// The lens distortion as a dict (None for a pinhole camera).
    #[getter]
    fn distortion<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let d = PyDict::new(py);
        match self.inner.distortion {
            Distortion::None => return Ok(None),
            Distortion::PlumbBob { k1, k2, p1, p2, k3 } => {
                d.set_item("model", "plumb_bob")?;
                d.set_item("coefficients", vec![k1, k2, p1, p2, k3])?;
            }
            Distortion::Visp { kud, kdu } => {
                d.set_item("model", "visp")?;
                d.set_item("kud", kud)?;
                d.set_item("kdu", kdu)?;
            }
        }
        Ok(Some(d))
    }

    /// The calibration matrix K (3, 3) of eq. (2).
    #[getter]
    #[allow(non_snake_case)]
    fn K<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix3(py, &self.inner.camera.k())
    }

    /// Normalized coordinates m = K⁻¹ p (N, 3) of measured pixels (N, 2), the distortion
    /// removed; a row of NaN where it cannot be inverted.
    fn normalize<'py>(
        &self,
        py: Python<'py>,
        pixels: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat = rows(pixels, 2, "pixels")?;
        let out: Vec<Option<[f64; 3]>> = flat
            .chunks_exact(2)
            .map(|p| {
                self.inner
                    .normalize(&nalgebra::Vector2::new(p[0], p[1]))
                    .map(|m| [m.x, m.y, m.z])
            })
            .collect();
        Ok(crate::convert::points_array(py, out.into_iter()))
    }

    /// The (distorted) pixels (N, 2) of points (N, 3) in the camera frame; a row of NaN for a
    /// point not in front of the camera.
    fn project<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let points = vec3s(points, "points", false)?;
        Ok(pixel_array(
            py,
            points
                .iter()
                .map(|x| (x.z > 0.0).then(|| self.inner.to_pixel(x))),
        ))
    }

    fn __repr__(&self) -> String {
        let c = &self.inner.camera;
        let d = match self.inner.distortion {
            Distortion::None => String::new(),
            Distortion::PlumbBob { .. } => ", distortion=plumb_bob".into(),
            Distortion::Visp { .. } => ", distortion=visp".into(),
        };
        format!(
            "Camera(fx={}, fy={}, cx={}, cy={}, width={}, height={}{d})",
            c.fx, c.fy, c.cx, c.cy, c.width, c.height
        )
    }

    fn __eq__(&self, other: &Camera) -> bool {
        self.inner == other.inner
    }
}

fn distortion_from_dict(d: &Bound<'_, PyDict>) -> PyResult<Distortion> {
    let model: String = d
        .get_item("model")?
        .ok_or_else(|| value_error("distortion: needs a \"model\" (plumb_bob, visp or none)"))?
        .extract()?;
    let number = |key: &str| -> PyResult<f64> {
        d.get_item(key)?
            .ok_or_else(|| value_error(format!("distortion: the {model} model needs {key:?}")))?
            .extract()
    };
    let distortion = match model.as_str() {
        "none" => Distortion::None,
        "plumb_bob" => {
            let coefficients: Vec<f64> = d
                .get_item("coefficients")?
                .ok_or_else(|| value_error("distortion: plumb_bob needs \"coefficients\""))?
                .extract()?;
            Distortion::plumb_bob(&coefficients).map_err(value_error)?
        }
        "visp" => Distortion::Visp {
            kud: number("kud")?,
            kdu: number("kdu")?,
        },
        other => {
            return Err(value_error(format!(
                "distortion: unknown model {other:?} (known: plumb_bob, visp, none)"
            )))
        }
    };
    Ok(distortion)
}

pub fn matrix3<'py>(py: Python<'py>, m: &Matrix3<f64>) -> Bound<'py, PyArray2<f64>> {
    // nalgebra is column-major: the transpose's storage is the row-major order numpy wants.
    let flat: Vec<f64> = m.transpose().as_slice().to_vec();
    PyArray1::from_vec(py, flat)
        .reshape([3, 3])
        .expect("9 elements")
}

/// A rigid transformation a_from_b on SE(3): X_a = R X_b + t, with R = exp([θu]×).
///
/// Pose(t=(0, 0, 0), thetau=(0, 0, 0)): t in metres, θu in radians. Pose.from_matrix(M)
/// takes a 4×4 homogeneous matrix. `a_from_b @ b_from_c` composes; `.inverse()` inverts.
#[pyclass(module = "trifocal_servo", frozen, from_py_object)]
#[derive(Clone, Copy)]
pub struct Pose {
    pub inner: geometry::Pose,
}

#[pymethods]
impl Pose {
    #[new]
    #[pyo3(signature = (t=None, thetau=None))]
    fn new(t: Option<&Bound<'_, PyAny>>, thetau: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let t = t.map(|t| vec3(t, "t")).transpose()?.unwrap_or_default();
        let tu = thetau
            .map(|u| vec3(u, "thetau"))
            .transpose()?
            .unwrap_or_default();
        let inner = geometry::Pose::from_thetau(t, tu);
        if !inner.is_finite() {
            return Err(value_error("Pose: t and thetau must be finite"));
        }
        Ok(Pose { inner })
    }

    /// The pose of a 4×4 homogeneous matrix [R t; 0 1] (R projected on SO(3)).
    #[staticmethod]
    fn from_matrix(m: &Bound<'_, PyAny>) -> PyResult<Self> {
        let flat = fixed(m, &[4, 4], "matrix")?;
        let m = Matrix4::from_row_slice(&flat);
        let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
        let t = m.fixed_view::<3, 1>(0, 3).into_owned();
        Ok(Pose {
            inner: geometry::Pose::new(geometry::nearest_rotation(&r), t),
        })
    }

    /// The identity.
    #[staticmethod]
    fn identity() -> Self {
        Pose {
            inner: geometry::Pose::identity(),
        }
    }

    /// exp(dt·[v; ω]): the motion of a frame moving for dt seconds with the twist [v; ω]
    /// expressed in itself (what `SimulatedCamera.apply` composes on the right).
    #[staticmethod]
    fn exp(v: &Bound<'_, PyAny>, w: &Bound<'_, PyAny>, dt: f64) -> PyResult<Self> {
        let twist = Twist::new(vec3(v, "v")?, vec3(w, "w")?);
        Ok(Pose {
            inner: geometry::Pose::exp(&twist, dt),
        })
    }

    /// The translation t (3,), metres.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.translation)
    }

    /// The rotation vector θu (3,), radians (robust near π).
    #[getter]
    fn thetau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.thetau())
    }

    /// The rotation matrix R (3, 3).
    #[getter]
    #[allow(non_snake_case)]
    fn R<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix3(py, &self.inner.rotation_matrix())
    }

    /// The 4×4 homogeneous matrix.
    #[getter]
    fn matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let mut m = Matrix4::<f64>::identity();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.inner.rotation_matrix());
        m.fixed_view_mut::<3, 1>(0, 3)
            .copy_from(&self.inner.translation);
        m.transpose()
            .as_slice()
            .to_pyarray(py)
            .reshape([4, 4])
            .expect("16 elements")
    }

    /// b_from_a.
    fn inverse(&self) -> Self {
        Pose {
            inner: self.inner.inverse(),
        }
    }

    /// Points (N, 3) or one point (3,) of frame b in frame a.
    fn transform<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let ndim: usize = py
            .import("numpy")?
            .call_method1("ndim", (points,))?
            .extract()?;
        if ndim == 1 {
            let x = vec3(points, "points")?;
            return Ok(array3(py, &self.inner.transform(&x)).into_any());
        }
        let xs = vec3s(points, "points", false)?;
        let out = xs.iter().map(|x| {
            let y = self.inner.transform(x);
            Some([y.x, y.y, y.z])
        });
        Ok(crate::convert::points_array(py, out.collect::<Vec<_>>().into_iter()).into_any())
    }

    /// (distance between the origins in metres, rotation angle between the frames in radians).
    fn distance_to(&self, other: &Pose) -> (f64, f64) {
        self.inner.distance_to(&other.inner)
    }

    fn __matmul__(&self, other: &Pose) -> Pose {
        Pose {
            inner: self.inner.compose(&other.inner),
        }
    }

    fn __repr__(&self) -> String {
        let t = self.inner.translation;
        let u = self.inner.thetau();
        format!(
            "Pose(t=[{}, {}, {}], thetau=[{}, {}, {}])",
            t.x, t.y, t.z, u.x, u.y, u.z
        )
    }
}

/// The simulator's camera (as ViSP's vpSimulatorCamera): a free-flying camera at pose
/// ᵈM_c among scene points given in the desired camera frame, moved by twists in its own frame,
/// ᵈM_c ← ᵈM_c · exp(dt·[v; ω]), exactly as `simulate` moves it.
///
/// SimulatedCamera(camera, points, pose): points (N, 3) in the desired frame (metres), pose
/// the camera's pose in the desired frame (a Pose; default: at the desired pose).
#[pyclass(module = "trifocal_servo")]
pub struct SimulatedCamera {
    pub inner: sim::Simulator,
}

#[pymethods]
impl SimulatedCamera {
    #[new]
    #[pyo3(signature = (camera, points, pose=None))]
    fn new(camera: &Camera, points: &Bound<'_, PyAny>, pose: Option<Pose>) -> PyResult<Self> {
        let points = vec3s(points, "points", false)?;
        Ok(SimulatedCamera {
            inner: sim::Simulator::new(
                camera.inner.camera,
                points,
                pose.map_or_else(geometry::Pose::identity, |p| p.inner),
            ),
        })
    }

    /// ᵈM_c: the camera's pose in the desired frame.
    #[getter]
    fn get_pose(&self) -> Pose {
        Pose {
            inner: self.inner.desired_from_current,
        }
    }

    #[setter]
    fn set_pose(&mut self, pose: Pose) {
        self.inner.desired_from_current = pose.inner;
    }

    /// The true pixels (N, 2) of the points seen from the current pose; a row of NaN for a
    /// point behind the camera.
    fn pixels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let views = self.inner.project();
        pixel_array(py, views.iter().map(|v| v.visible_pixel()))
    }

    /// Whether each point is in front of the camera and inside the image (N,).
    fn in_image<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let views = self.inner.project();
        let flags: Vec<bool> = views.iter().map(|v| v.in_image).collect();
        PyArray1::from_vec(py, flags)
    }

    /// The depth Z (N,) of each point in the camera frame (metres).
    fn depths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let views = self.inner.project();
        PyArray1::from_vec(py, views.iter().map(|v| v.depth).collect())
    }

    /// Moves the camera for dt seconds with the twist [v; ω] (m/s, rad/s, camera frame).
    fn apply(&mut self, v: &Bound<'_, PyAny>, w: &Bound<'_, PyAny>, dt: f64) -> PyResult<()> {
        let twist = Twist::new(vec3(v, "v")?, vec3(w, "w")?);
        if !(twist.is_finite() && dt.is_finite() && dt >= 0.0) {
            return Err(value_error("apply: v, w must be finite and dt ≥ 0"));
        }
        self.inner.apply(&twist, dt);
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!(
            "SimulatedCamera({} points, pose={})",
            self.inner.points.len(),
            Pose {
                inner: self.inner.desired_from_current
            }
            .__repr__()
        )
    }
}
