//! The trackers over numpy images: `BlobTracker` (dark blobs, in the spirit of ViSP's vpDot2)
//! and `CornerTracker` (pyramidal Lucas–Kanade), with their detectors. Images are 8-bit grey
//! `(H, W)` arrays (an `(H, W, 3)` RGB array is converted to grey); points are `(N, 2)` pixels,
//! a row of NaN for a point lost.

use crate::convert::{pixel_array, pixels, settings, value_error};
use nalgebra::Vector2;
use numpy::{PyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vision::{BlobTrackerParams, CornerParams, GrayImage};

/// A numpy uint8 image `(H, W)` (or RGB `(H, W, 3)`, made grey) as a grey image.
fn gray(image: &Bound<'_, PyAny>) -> PyResult<GrayImage> {
    let array: PyReadonlyArrayDyn<'_, u8> = image.extract().map_err(|_| {
        value_error("image: expected a numpy uint8 array of shape (H, W) or (H, W, 3)")
    })?;
    let shape = array.shape().to_vec();
    let data: Vec<u8> = array.as_array().iter().copied().collect();
    let size = |h: usize, w: usize| -> PyResult<(u32, u32)> {
        match (u32::try_from(w), u32::try_from(h)) {
            (Ok(w), Ok(h)) if w > 0 && h > 0 => Ok((w, h)),
            _ => Err(value_error(format!("image: unusable size {shape:?}"))),
        }
    };
    match shape[..] {
        [h, w] => {
            let (w, h) = size(h, w)?;
            Ok(GrayImage::from_raw(w, h, data).expect("h·w bytes"))
        }
        [h, w, 3] => {
            let (w, h) = size(h, w)?;
            let rgb = image::RgbImage::from_raw(w, h, data).expect("h·w·3 bytes");
            Ok(image::DynamicImage::ImageRgb8(rgb).into_luma8())
        }
        _ => Err(value_error(format!(
            "image: expected a numpy uint8 array of shape (H, W) or (H, W, 3), got shape {shape:?}"
        ))),
    }
}

fn vectors(points: &[[f64; 2]]) -> Vec<Vector2<f64>> {
    points.iter().map(|p| Vector2::new(p[0], p[1])).collect()
}

/// What both trackers wrap: the tracker, the first image's size (every later image must have
/// it) and the buffer of the last frame's pixels.
struct Tracking<T> {
    inner: T,
    size: (u32, u32),
    out: Vec<Option<Vector2<f64>>>,
}

/// The one call the wrappers share: track a frame into the buffer.
trait Frames: Send {
    fn points(&self) -> usize;
    fn track_into(&mut self, image: &GrayImage, out: &mut [Option<Vector2<f64>>]);
    /// The last measured pixel of each point (None while lost).
    fn last_positions(&self) -> Vec<Option<Vector2<f64>>>;
}

/// [`Frames`] for a tracker whose `len` and `track` are its own, and whose last positions are
/// `positions(tracker)`.
macro_rules! frames {
    ($tracker:ty, $positions:expr) => {
        impl Frames for $tracker {
            fn points(&self) -> usize {
                self.len()
            }
            fn track_into(&mut self, image: &GrayImage, out: &mut [Option<Vector2<f64>>]) {
                self.track(image, out)
            }
            fn last_positions(&self) -> Vec<Option<Vector2<f64>>> {
                ($positions)(self)
            }
        }
    };
}
frames!(vision::BlobTracker, |t: &vision::BlobTracker| t
    .positions()
    .collect());
frames!(vision::CornerTracker, |t: &vision::CornerTracker| t
    .positions()
    .to_vec());

/// The `#[pymethods]` of a tracker class: its own `methods`, then what every tracker has
/// (`track`, `positions`, `len()` and `repr()`); `what` names its points in the docs.
macro_rules! tracker_methods {
    ($class:ident, $what:literal, { $($methods:tt)* }) => {
        #[pymethods]
        impl $class {
            $($methods)*

            #[doc = concat!("Tracks the ", $what, " in the next image: their pixels (N, 2), a row of NaN for a lost one.")]
            fn track<'py>(
                &mut self,
                py: Python<'py>,
                image: &Bound<'py, PyAny>,
            ) -> PyResult<Bound<'py, PyArray2<f64>>> {
                self.0.track(py, image)
            }

            /// The last measured pixel of each point (N, 2), NaN while lost.
            #[getter]
            fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
                pixel_array(py, self.0.inner.last_positions().into_iter())
            }

            fn __len__(&self) -> usize {
                self.0.inner.points()
            }

            fn __repr__(&self) -> String {
                format!(concat!(stringify!($class), "({} ", $what, ")"), self.0.inner.points())
            }
        }
    };
}

impl<T: Frames> Tracking<T> {
    fn new(inner: T, image: &GrayImage) -> Self {
        let out = vec![None; inner.points()];
        Tracking {
            inner,
            size: image.dimensions(),
            out,
        }
    }

    /// The next image (same size as the first), tracked without the GIL: pixels (N, 2), NaN
    /// rows for lost points.
    fn track<'py>(
        &mut self,
        py: Python<'py>,
        image: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let image = gray(image)?;
        same_size(&image, self.size, "image")?;
        let (inner, out) = (&mut self.inner, &mut self.out);
        py.detach(|| inner.track_into(&image, out));
        Ok(pixel_array(py, self.out.iter().copied()))
    }
}

fn same_size(image: &GrayImage, size: (u32, u32), what: &str) -> PyResult<()> {
    if image.dimensions() == size {
        Ok(())
    } else {
        Err(value_error(format!(
            "{what}: {}x{} pixels, the first image has {}x{}",
            image.width(),
            image.height(),
            size.0,
            size.1
        )))
    }
}

/// A tracker of dark blobs (the paper's black dots), in the spirit of ViSP's vpDot2: each blob
/// is searched in a window around its predicted position (threshold halfway between the
/// window's background and darkest levels, 4-connected components, intensity-weighted
/// centroid, area and elongation gates); a blob it cannot find is reported lost, never guessed.
///
/// BlobTracker(image, seeds, **params): the blob nearest to each seed pixel (N, 2) of the first
/// image. BlobTracker.detect(image, **params): every dark blob of the image, in raster order.
/// params: the fields of a scenario's [tracker] table (search_half_px=20, border_px=2,
/// min_area_px=4, area_ratio=2, shape_ratio=2, min_contrast=30).
#[pyclass(module = "trifocal_servo")]
pub struct BlobTracker(Tracking<vision::BlobTracker>);

tracker_methods!(BlobTracker, "blobs", {
    #[new]
    #[pyo3(signature = (image, seeds, **params))]
    fn new(
        image: &Bound<'_, PyAny>,
        seeds: &Bound<'_, PyAny>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let image = gray(image)?;
        let seeds = vectors(&pixels(seeds, "seeds")?);
        let params: BlobTrackerParams = settings(params, "params")?;
        let inner = vision::BlobTracker::new(&image, &seeds, params).map_err(value_error)?;
        Ok(BlobTracker(Tracking::new(inner, &image)))
    }

    /// Tracks every dark blob of `image` (ids in raster order).
    #[staticmethod]
    #[pyo3(signature = (image, **params))]
    fn detect(image: &Bound<'_, PyAny>, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let image = gray(image)?;
        let params: BlobTrackerParams = settings(params, "params")?;
        params.validate().map_err(value_error)?;
        let blobs = vision::detect_blobs(&image, &params);
        if blobs.is_empty() {
            return Err(value_error("image: no dark blob found"));
        }
        let inner = vision::BlobTracker::from_blobs(&blobs, params).map_err(value_error)?;
        Ok(BlobTracker(Tracking::new(inner, &image)))
    }
});

/// The dark blobs of an image: their centres (M, 2), in raster order (params as BlobTracker).
#[pyfunction]
#[pyo3(signature = (image, **params))]
pub fn detect_blobs<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let image = gray(image)?;
    let params: BlobTrackerParams = settings(params, "params")?;
    params.validate().map_err(value_error)?;
    let blobs = vision::detect_blobs(&image, &params);
    Ok(pixel_array(py, blobs.iter().map(|b| Some(b.centre))))
}

/// A corner tracker: pyramidal Lucas–Kanade with a forward–backward check and an affine
/// refinement against each corner's reference window; a track that fails a check is lost.
///
/// CornerTracker(image, points, **params): follows the pixels (N, 2) of the first image.
/// CornerTracker.detect(image, **params): the Shi–Tomasi corners of the image, strongest first.
/// `set_goal(image, points)`: the desired image of a servo task and each point's pixel there;
/// the tracks are then measured against the desired image's windows and end exactly on the
/// desired pixels back at the goal. params: max_corners=100, quality=0.05, min_distance=10,
/// window_half=7, levels=3, iterations=30, epsilon_px=0.001, max_fb_error_px=0.3,
/// max_residual=12, renew_affine=0.15, goal_lock_px=0.5.
#[pyclass(module = "trifocal_servo")]
pub struct CornerTracker(Tracking<vision::CornerTracker>);

tracker_methods!(CornerTracker, "points", {
    #[new]
    #[pyo3(signature = (image, points, **params))]
    fn new(
        image: &Bound<'_, PyAny>,
        points: &Bound<'_, PyAny>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let image = gray(image)?;
        let points = vectors(&pixels(points, "points")?);
        let params = corner_params(params)?;
        let inner = vision::CornerTracker::with_points(&image, &points, params);
        Ok(CornerTracker(Tracking::new(inner, &image)))
    }

    /// Tracks the Shi–Tomasi corners of `image`, strongest first.
    #[staticmethod]
    #[pyo3(signature = (image, **params))]
    fn detect(image: &Bound<'_, PyAny>, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let image = gray(image)?;
        let params = corner_params(params)?;
        let inner = vision::CornerTracker::detect(&image, params);
        if inner.is_empty() {
            return Err(value_error("image: no corner found"));
        }
        Ok(CornerTracker(Tracking::new(inner, &image)))
    }

    /// The desired image and each point's pixel in it (N, 2; a row of NaN: no goal for it).
    fn set_goal(&mut self, image: &Bound<'_, PyAny>, points: &Bound<'_, PyAny>) -> PyResult<()> {
        let image = gray(image)?;
        same_size(&image, self.0.size, "image")?;
        let goal: Vec<Option<Vector2<f64>>> = crate::convert::tracked_pixels(points, "points")?
            .into_iter()
            .map(|p| p.map(|p| Vector2::new(p[0], p[1])))
            .collect();
        self.0.inner.set_goal(&image, &goal).map_err(value_error)
    }
    /// Whether each point's last measurement came from its window in the desired image.
    #[getter]
    fn locked_to_goal(&self) -> Vec<bool> {
        self.0.inner.locked_to_goal().to_vec()
    }
});

fn corner_params(params: Option<&Bound<'_, PyDict>>) -> PyResult<CornerParams> {
    let params: CornerParams = settings(params, "params")?;
    if params.max_corners == 0 {
        return Err(value_error("max_corners: must be at least 1"));
    }
    Ok(params)
}

/// The Shi–Tomasi corners of an image (M, 2), strongest first (params as CornerTracker).
#[pyfunction]
#[pyo3(signature = (image, **params))]
pub fn shi_tomasi<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let image = gray(image)?;
    let params = corner_params(params)?;
    let corners = vision::shi_tomasi(&image, &params);
    Ok(pixel_array(py, corners.into_iter().map(Some)))
}
