//! Between Python and the library: numpy arrays of points in and out (a lost point is a row of
//! NaN), JSON-shaped data (summaries, study files, parameter tables) through Python's `json`
//! module so that a dict is exactly what the file holds, and errors as `ValueError`.

use geometry::Vec3;
use nalgebra::Vector2;
use numpy::{
    PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Serialize;

/// A `ValueError` with the library's one-line message.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// `obj` as a float64 array of `cols` columns (one point per row), copied row-major.
/// `(cols,)` is one point. Error messages name `what`.
pub fn rows(obj: &Bound<'_, PyAny>, cols: usize, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, f64>>() {
        if a.shape()[1] == cols {
            let view = a.as_array();
            return Ok(match view.as_slice() {
                Some(s) => s.to_vec(),
                None => view.iter().copied().collect(),
            });
        }
    }
    let np = obj.py().import("numpy")?;
    let array = np
        .call_method1("asarray", (obj, "float64"))
        .map_err(|e| value_error(format!("{what}: not an array of numbers ({e})")))?;
    let array = array
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| value_error(format!("{what}: not an array of numbers")))?;
    let shape = array.shape().to_vec();
    let ok = match shape[..] {
        [n] => n == cols,
        [_, c] => c == cols,
        _ => false,
    };
    if !ok {
        let point = if cols == 2 { "(u, v)" } else { "(x, y, z)" };
        return Err(value_error(format!(
            "{what}: expected an (N, {cols}) array, one {point} per row (got shape {shape:?})"
        )));
    }
    Ok(array.readonly().as_array().iter().copied().collect())
}

/// `obj` as a float64 array of exactly `shape`, its elements in row-major order, all finite.
pub fn fixed(obj: &Bound<'_, PyAny>, shape: &[usize], what: &str) -> PyResult<Vec<f64>> {
    let np = obj.py().import("numpy")?;
    let wrong = || {
        value_error(format!(
            "{what}: expected a finite array of shape {shape:?}"
        ))
    };
    let array = np
        .call_method1("asarray", (obj, "float64"))
        .map_err(|_| wrong())?
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| wrong())?;
    if array.shape() != shape {
        return Err(wrong());
    }
    let flat: Vec<f64> = array.readonly().as_array().iter().copied().collect();
    if flat.iter().any(|x| !x.is_finite()) {
        return Err(wrong());
    }
    Ok(flat)
}

/// Pixels `(N, 2)`, every one finite.
pub fn pixels(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<[f64; 2]>> {
    let flat = rows(obj, 2, what)?;
    let out: Vec<[f64; 2]> = flat.chunks_exact(2).map(|p| [p[0], p[1]]).collect();
    if let Some(i) = out
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(value_error(format!("{what}: point {i} is not finite")));
    }
    Ok(out)
}

/// Pixels `(N, 2)` where a row of NaN is a point not measured (a row with one NaN is passed on
/// as it is, for the library to refuse with its message).
pub fn tracked_pixels(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Option<[f64; 2]>>> {
    let flat = rows(obj, 2, what)?;
    Ok(flat
        .chunks_exact(2)
        .map(|p| (!(p[0].is_nan() && p[1].is_nan())).then_some([p[0], p[1]]))
        .collect())
}

/// Points `(N, 3)` (or `(N, 2)` normalized coordinates, completed with z = 1 when `cols2` is
/// allowed).
pub fn vec3s(obj: &Bound<'_, PyAny>, what: &str, homogeneous_2d: bool) -> PyResult<Vec<Vec3>> {
    if homogeneous_2d {
        if let Ok(flat) = rows(obj, 2, what) {
            return Ok(flat
                .chunks_exact(2)
                .map(|p| Vec3::new(p[0], p[1], 1.0))
                .collect());
        }
    }
    let flat = rows(obj, 3, what)?;
    Ok(flat
        .chunks_exact(3)
        .map(|p| Vec3::new(p[0], p[1], p[2]))
        .collect())
}

/// One 3-vector.
pub fn vec3(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec3> {
    match vec3s(obj, what, false)?[..] {
        [v] => Ok(v),
        _ => Err(value_error(format!("{what}: expected 3 numbers"))),
    }
}

/// A 3-vector as a numpy array `(3,)`.
pub fn array3<'py>(py: Python<'py>, v: &Vec3) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// Points as an `(N, cols)` array; None is a row of NaN.
pub fn points_array<'py, const C: usize>(
    py: Python<'py>,
    points: impl ExactSizeIterator<Item = Option<[f64; C]>>,
) -> Bound<'py, PyArray2<f64>> {
    let n = points.len();
    let mut flat = Vec::with_capacity(n * C);
    for p in points {
        flat.extend_from_slice(&p.unwrap_or([f64::NAN; C]));
    }
    let array = PyArray1::from_vec(py, flat);
    array
        .reshape([n, C])
        .expect("n·C elements reshape to (n, C)")
}

/// Pixels as an `(N, 2)` array (None: a row of NaN).
pub fn pixel_array<'py>(
    py: Python<'py>,
    points: impl ExactSizeIterator<Item = Option<Vector2<f64>>>,
) -> Bound<'py, PyArray2<f64>> {
    points_array(py, points.map(|p| p.map(|p| [p.x, p.y])))
}

/// A serializable value as the Python object `json.loads` makes of its JSON text: a summary as
/// this dict is exactly what `summary.json` holds.
pub fn to_python(py: Python<'_>, value: &impl Serialize) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(value).map_err(value_error)?;
    let json = py.import("json")?;
    Ok(json.call_method1("loads", (text,))?.unbind())
}

/// A Python dict (or any JSON-shaped value) as JSON, through `json.dumps`; NaN and infinities
/// are refused, as JSON has none.
pub fn to_json(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<serde_json::Value> {
    let json = obj.py().import("json")?;
    let kwargs = PyDict::new(obj.py());
    kwargs.set_item("allow_nan", false)?;
    let text: String = json
        .call_method("dumps", (obj,), Some(&kwargs))
        .and_then(|t| t.extract())
        .map_err(|e| value_error(format!("{what}: {e}")))?;
    serde_json::from_str(&text).map_err(|e| value_error(format!("{what}: {e}")))
}

/// Keyword settings into a settings struct with serde defaults (`deny_unknown_fields` makes a
/// misspelt name an error that lists the known ones).
pub fn settings<T: serde::de::DeserializeOwned + Default>(
    kwargs: Option<&Bound<'_, PyDict>>,
    what: &str,
) -> PyResult<T> {
    match kwargs {
        None => Ok(T::default()),
        Some(kwargs) => {
            let value = to_json(kwargs.as_any(), what)?;
            serde_json::from_value(value).map_err(|e| value_error(format!("{what}: {e}")))
        }
    }
}
