//! `trifocal_servo._native`: the Python module of trifocal-servo (PyO3, numpy).
//!
//! A thin layer over the library crates: every result, summary and error message is the one the
//! command line makes from the same library calls (`sim::simulate`, `sim::compare_methods`,
//! `sim::run_study`, `servo::LiveSession`, …); this crate only converts between numpy arrays,
//! Python objects and the library's types. Bad input raises `ValueError` with the library's
//! one-line message; long runs release the GIL.

#![deny(missing_docs)]

mod camera;
mod convert;
mod live;
mod runs;
mod tensor;
mod trackers;

use pyo3::prelude::*;

#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<camera::Camera>()?;
    m.add_class::<camera::Pose>()?;
    m.add_class::<camera::SimulatedCamera>()?;
    m.add_class::<runs::Scenario>()?;
    m.add_class::<runs::Simulation>()?;
    m.add_class::<live::LiveSession>()?;
    m.add_class::<live::Step>()?;
    m.add_class::<tensor::TrifocalTensor>()?;
    m.add_class::<trackers::BlobTracker>()?;
    m.add_class::<trackers::CornerTracker>()?;
    m.add_function(wrap_pyfunction!(runs::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(runs::compare, m)?)?;
    m.add_function(wrap_pyfunction!(runs::study, m)?)?;
    m.add_function(wrap_pyfunction!(runs::methods, m)?)?;
    m.add_function(wrap_pyfunction!(tensor::estimate, m)?)?;
    m.add_function(wrap_pyfunction!(trackers::detect_blobs, m)?)?;
    m.add_function(wrap_pyfunction!(trackers::shi_tomasi, m)?)?;
    Ok(())
}
