//! `LiveSession`: the live loop of a real robot (`servo::LiveSession`, what `serve` runs), pixels
//! in as numpy arrays, the twist out as a `Step`.

use crate::camera::Camera;
use crate::convert::{array3, pixels, to_json, tracked_pixels, value_error};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use servo::{live_params, LiveOptions, LiveSetup, LiveStatus, Method, TwistLimits};

/// A live visual servoing session for a real eye-in-hand robot.
///
/// LiveSession(camera, initial, desired, method="trifocal", params=None, ids=None,
///             linear_limit=0.5, angular_limit=1.0, max_dt=1.0)
///
/// camera: a Camera (its distortion is removed from every pixel). initial, desired: the
/// pixels (N, 2) of the points in the image at the start and at the goal, in the tracker's
/// order (≥ 8 non-coplanar points for "trifocal"). method: a name of `methods()`. params: that
/// method's own table, the keys of a scenario's [trifocal] table (e.g. {"k1": 0.2,
/// "stop_error": 0.05}); as in `serve`, the trifocal law's robust estimate is on unless
/// params say "robust": False. ids: the tracker's integer id of each point (default 0..N-1).
/// linear_limit, angular_limit: the largest ‖v‖ (m/s) and ‖ω‖ (rad/s) commanded (the twist is
/// scaled as a whole, its direction kept). max_dt: a frame later than this (s) is refused.
///
/// Then once per image: `step(points, dt)` with the tracked pixels (N, 2) in the order of
/// `initial` (a row of NaN for a point the tracker lost) and the seconds since the last image;
/// it returns a Step: the twist v, w (numpy (3,), m/s and rad/s, in the current camera frame:
/// x right, y down, z along the optical axis), error_norm, status ("running", "converged" with
/// a zero twist, "failed" with a zero twist and a reason), mismatched (ids the robust estimate
/// ignored) and warning (a fragile geometry). A collinear or planar target is refused here
/// with ValueError; `warnings` lists the weaker concerns (nearly collinear points, weak
/// parallax, a start near an unstable equilibrium). A frame that cannot be used (wrong point
/// count, a pixel not finite or far outside the image, a bad dt) raises ValueError: command
/// a zero twist then.
#[pyclass(module = "trifocal_servo")]
pub struct LiveSession {
    /// Behind a mutex only to be `Sync` (a controller is `Send`); `&mut self` methods reach it
    /// with `get_mut`, without locking.
    inner: std::sync::Mutex<servo::LiveSession>,
}

#[pymethods]
impl LiveSession {
    #[new]
    #[pyo3(signature = (camera, initial, desired, method="trifocal", params=None, ids=None,
                        linear_limit=None, angular_limit=None, max_dt=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        camera: &Camera,
        initial: &Bound<'_, PyAny>,
        desired: &Bound<'_, PyAny>,
        method: &str,
        params: Option<&Bound<'_, PyDict>>,
        ids: Option<Vec<u64>>,
        linear_limit: Option<f64>,
        angular_limit: Option<f64>,
        max_dt: Option<f64>,
    ) -> PyResult<Self> {
        let initial = pixels(initial, "initial")?;
        let desired = pixels(desired, "desired")?;
        let method = Method::from_name(method).map_err(|e| value_error(format!("method: {e}")))?;
        let table = params.map(|p| to_json(p.as_any(), "params")).transpose()?;
        let params = live_params(method, table).map_err(value_error)?;
        let mut options = LiveOptions::default();
        options.limits = TwistLimits {
            linear: linear_limit.unwrap_or(options.limits.linear),
            angular: angular_limit.unwrap_or(options.limits.angular),
        };
        options.max_dt = max_dt.unwrap_or(options.max_dt);
        let inner = servo::LiveSession::new(&LiveSetup {
            camera: &camera.inner,
            initial: &initial,
            desired: &desired,
            ids: ids.as_deref(),
            method,
            params: &params,
            options,
        })
        .map_err(value_error)?;
        Ok(LiveSession {
            inner: std::sync::Mutex::new(inner),
        })
    }

    /// One image: the tracked pixels (N, 2) in the order of the set-up, a row of NaN for a lost
    /// point, and the seconds since the previous image. Returns the Step to command.
    fn step(&mut self, points: &Bound<'_, PyAny>, dt: f64) -> PyResult<Step> {
        let frame = tracked_pixels(points, "points")?;
        let session = self.session_mut();
        let out = session.frame(&frame, dt).map_err(value_error)?;
        Ok(step_of(session, out))
    }

    /// One image by id: points[i] (a row of (N, 2), NaN = lost) is the pixel of the point
    /// ids[i]; points not listed are lost.
    fn step_by_id(&mut self, ids: Vec<u64>, points: &Bound<'_, PyAny>, dt: f64) -> PyResult<Step> {
        let frame = tracked_pixels(points, "points")?;
        let session = self.session_mut();
        let out = session.frame_by_id(&ids, &frame, dt).map_err(value_error)?;
        Ok(step_of(session, out))
    }

    /// The method's registry name.
    #[getter]
    fn method(&self) -> &'static str {
        self.session().method_name()
    }

    /// The ids of the points, in the order of the set-up.
    #[getter]
    fn ids(&self) -> Vec<u64> {
        self.session().ids().to_vec()
    }

    /// Warnings about the geometry found at set-up.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.session().warnings().to_vec()
    }

    /// The method's notes from its construction (assumptions, Algorithm 2's error selection).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.session().notes().to_vec()
    }

    fn __len__(&self) -> usize {
        self.session().ids().len()
    }

    fn __repr__(&self) -> String {
        let session = self.session();
        format!(
            "LiveSession(method={:?}, points={})",
            session.method_name(),
            session.ids().len()
        )
    }
}

impl LiveSession {
    fn session(&self) -> std::sync::MutexGuard<'_, servo::LiveSession> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn session_mut(&mut self) -> &mut servo::LiveSession {
        self.inner.get_mut().unwrap_or_else(|e| e.into_inner())
    }
}

fn step_of(session: &servo::LiveSession, out: servo::LiveOutput) -> Step {
    {
        let notes = session.frame_notes(&out);
        let reason = match &out.status {
            LiveStatus::Failed(r) => Some(r.clone()),
            _ => None,
        };
        Step {
            v: out.twist.v.into(),
            w: out.twist.w.into(),
            error_norm: out.error_norm,
            status: out.status.name(),
            reason,
            mismatched: notes.mismatched,
            warning: notes.warning,
        }
    }
}

/// What to command after one image (LiveSession.step).
///
/// v, w: the camera twist (numpy (3,), m/s and rad/s, current camera frame), saturated to the
/// session's limits, zero unless status is "running". error_norm: ‖e‖ of the method's task
/// error (None when the step failed). status: "running", "converged" or "failed". reason: why
/// the step failed (None otherwise). mismatched: ids the robust estimate ignored. warning: a
/// fragile geometry (fewer than 8 points tracked, nearly collinear points, many mismatches).
#[pyclass(module = "trifocal_servo", frozen)]
pub struct Step {
    v: [f64; 3],
    w: [f64; 3],
    #[pyo3(get)]
    error_norm: Option<f64>,
    #[pyo3(get)]
    status: &'static str,
    #[pyo3(get)]
    reason: Option<String>,
    #[pyo3(get)]
    mismatched: Vec<u64>,
    #[pyo3(get)]
    warning: Option<String>,
}

#[pymethods]
impl Step {
    /// Linear velocity (3,), m/s.
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.v.into())
    }

    /// Angular velocity (3,), rad/s.
    #[getter]
    fn w<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.w.into())
    }

    /// The twist [v; ω] (6,).
    #[getter]
    fn twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let t = [
            self.v[0], self.v[1], self.v[2], self.w[0], self.w[1], self.w[2],
        ];
        PyArray1::from_slice(py, &t)
    }

    /// status == "converged".
    #[getter]
    fn converged(&self) -> bool {
        self.status == "converged"
    }

    fn __repr__(&self) -> String {
        let e = self
            .error_norm
            .map_or_else(|| "None".to_string(), |e| format!("{e}"));
        let mut s = format!(
            "Step(status={:?}, v=[{}, {}, {}], w=[{}, {}, {}], error_norm={e}",
            self.status, self.v[0], self.v[1], self.v[2], self.w[0], self.w[1], self.w[2]
        );
        if let Some(r) = &self.reason {
            s.push_str(&format!(", reason={r:?}"));
        }
        if !self.mismatched.is_empty() {
            s.push_str(&format!(", mismatched={:?}", self.mismatched));
        }
        if let Some(w) = &self.warning {
            s.push_str(&format!(", warning={w:?}"));
        }
        s + ")"
    }
}
