//! `TrifocalTensor`: the tensor of three views (eq. 1), its linear estimate from point triplets
//! (eq. 3) and point transfer (eq. 16), on numpy arrays of normalized coordinates.

use crate::camera::Pose;
use crate::convert::{fixed, points_array, value_error, vec3s};
use geometry::Mat3;
use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::prelude::*;

/// A trifocal tensor T = [T(1), T(2), T(3)] (§2.1 of Zhang, Chaumette and Chen): `array[j, k, l]`
/// is T(j+1) at row k, column l.
///
/// TrifocalTensor(array): from a (3, 3, 3) array. TrifocalTensor.from_poses(second_from_first,
/// third_from_first) is eq. (1); TrifocalTensor.estimate(m1, m2, m3) the linear estimate of
/// eq. (3) from ≥ 7 point triplets (normalized coordinates (N, 2) or (N, 3), x = K⁻¹ p), up to
/// scale and sign; `.transfer(m2, m3)` is eq. (16): the point of the first view from its images
/// in the second and third.
#[pyclass(module = "trifocal_servo", frozen)]
#[derive(Clone, Copy)]
pub struct TrifocalTensor {
    inner: geometry::TrifocalTensor,
}

#[pymethods]
impl TrifocalTensor {
    #[new]
    fn new(array: &Bound<'_, PyAny>) -> PyResult<Self> {
        let flat = fixed(array, &[3, 3, 3], "array")?;
        let slice = |j: usize| Mat3::from_row_slice(&flat[9 * j..9 * j + 9]);
        Ok(TrifocalTensor {
            inner: geometry::TrifocalTensor {
                t: [slice(0), slice(1), slice(2)],
            },
        })
    }

    /// Eq. (1): the tensor of the cameras [I | 0], second_from_first and third_from_first
    /// (Poses mapping first-view coordinates into the second and third views).
    #[staticmethod]
    fn from_poses(second_from_first: &Pose, third_from_first: &Pose) -> Self {
        TrifocalTensor {
            inner: geometry::TrifocalTensor::from_poses(
                &second_from_first.inner,
                &third_from_first.inner,
            ),
        }
    }

    /// Eq. (3): the linear estimate from ≥ 7 point triplets in normalized coordinates ((N, 2)
    /// or (N, 3) each), with Hartley normalization, by the SVD of the 9N × 27 design matrix.
    /// The scale and sign are arbitrary (eq. 11).
    #[staticmethod]
    fn estimate(
        py: Python<'_>,
        m1: &Bound<'_, PyAny>,
        m2: &Bound<'_, PyAny>,
        m3: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let (a, b, c) = (
            vec3s(m1, "m1", true)?,
            vec3s(m2, "m2", true)?,
            vec3s(m3, "m3", true)?,
        );
        let inner = py
            .detach(|| geometry::TrifocalTensor::estimate(&a, &b, &c))
            .map_err(value_error)?;
        Ok(TrifocalTensor { inner })
    }

    /// Eq. (16): the points (N, 3) of the first view (third coordinate 1) from their images in
    /// the second and third views; a row of NaN where the transfer is degenerate.
    fn transfer<'py>(
        &self,
        py: Python<'py>,
        m2: &Bound<'py, PyAny>,
        m3: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let (b, c) = (vec3s(m2, "m2", true)?, vec3s(m3, "m3", true)?);
        if b.len() != c.len() {
            return Err(value_error(format!(
                "m2 has {} points and m3 {}",
                b.len(),
                c.len()
            )));
        }
        let out: Vec<Option<[f64; 3]>> = b
            .iter()
            .zip(&c)
            .map(|(b, c)| geometry::transfer_point(&self.inner, b, c).map(|m| [m.x, m.y, m.z]))
            .collect();
        Ok(points_array(py, out.into_iter()))
    }

    /// The tensor as a (3, 3, 3) array, `array[j, k, l]` = T(j+1) at row k, column l.
    #[getter]
    fn array<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let mut flat = Vec::with_capacity(27);
        for m in &self.inner.t {
            flat.extend_from_slice(m.transpose().as_slice());
        }
        PyArray1::from_vec(py, flat)
            .reshape([3, 3, 3])
            .expect("27 elements")
    }

    /// The distance to another tensor up to scale and sign (both scaled to unit norm; the
    /// smaller of ‖a − b‖ and ‖a + b‖).
    fn distance(&self, other: &TrifocalTensor) -> f64 {
        self.inner.distance_up_to_scale(&other.inner)
    }

    /// The Frobenius norm.
    fn norm(&self) -> f64 {
        self.inner.norm_squared().sqrt()
    }

    fn __repr__(&self) -> String {
        format!("TrifocalTensor(norm={})", self.norm())
    }
}

/// Eq. (3): the linear estimate of the trifocal tensor from ≥ 7 point triplets (the same as
/// TrifocalTensor.estimate).
#[pyfunction]
pub fn estimate(
    py: Python<'_>,
    m1: &Bound<'_, PyAny>,
    m2: &Bound<'_, PyAny>,
    m3: &Bound<'_, PyAny>,
) -> PyResult<TrifocalTensor> {
    TrifocalTensor::estimate(py, m1, m2, m3)
}
