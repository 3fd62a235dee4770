//! Calibration files: the camera of a real set-up read from a ROS `camera_info` YAML file (the
//! output of OpenCV's calibration as written by ROS's `camera_calibration`, or OpenCV's own
//! FileStorage YAML with the same keys) or from ViSP's XML camera file (`vpXmlParserCamera`).
//! The only module of the crate that reads files (feature `io`).
//!
//! Every error is one line naming the file and the field.

use crate::{CalibratedCamera, Camera, Distortion};
use serde::Deserialize;
use std::path::Path;
use thiserror::Error;

/// Why a calibration file could not be used; each variant displays as one line naming the file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibrationError {
    /// The file could not be read.
    #[error("{file}: {}", crate::short_numbers(reason))]
    Read {
        /// The file, as its path was given.
        file: String,
        /// Why (not found, not UTF-8 text, …).
        reason: String,
    },
    /// The file is not valid YAML or XML.
    #[error("{file}: {}", crate::short_numbers(reason))]
    Syntax {
        /// The file.
        file: String,
        /// The parser's message.
        reason: String,
    },
    /// A field is missing or has an invalid value.
    #[error("{file}: {field}: {}", crate::short_numbers(reason))]
    Field {
        /// The file.
        file: String,
        /// The field (`camera_matrix.data`, `<camera> <model> <px>`, …).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// The error of a field of `file`: `field(name, reason)`.
fn field_error(file: &str) -> impl Fn(&str, String) -> CalibrationError + '_ {
    move |field, reason| CalibrationError::Field {
        file: file.to_string(),
        field: field.to_string(),
        reason,
    }
}

impl CalibratedCamera {
    /// Reads a ROS `camera_info` YAML file (`.yaml`, `.yml`) or a ViSP XML camera file (`.xml`,
    /// or any file whose first non-blank character is `<`).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, CalibrationError> {
        let path = path.as_ref();
        let (file, text) = read_text(path)?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let xml = match ext.as_deref() {
            Some("xml") => true,
            Some("yaml" | "yml") => false,
            _ => text.trim_start().starts_with('<'),
        };
        if xml {
            Self::from_visp_xml(&text, &file, None)
        } else {
            Self::from_ros_yaml(&text, &file)
        }
    }

    /// Like [`Self::load`], for images of `width` × `height` pixels: a file that gives a size
    /// must give that one, and a ViSP tracker configuration (`<conf><camera><u0><v0><px><py>`,
    /// as ViSP's model-based tracker reads, e.g. `mbt/cube.xml` of visp-images-data), which has
    /// none, takes it.
    pub fn load_for_images(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
    ) -> Result<Self, CalibrationError> {
        let path = path.as_ref();
        let (file, text) = read_text(path)?;
        let tracker_config = roxmltree::Document::parse(&text)
            .is_ok_and(|d| d.root_element().tag_name().name() == "conf");
        let camera = if tracker_config {
            Self::from_visp_tracker_xml(&text, &file, width, height)?
        } else {
            Self::load(path)?
        };
        let c = &camera.camera;
        if (c.width, c.height) != (width, height) {
            return Err(CalibrationError::Field {
                file,
                field: "image size".into(),
                reason: format!(
                    "the camera is {}x{}, the images are {width}x{height}",
                    c.width, c.height
                ),
            });
        }
        Ok(camera)
    }

    /// Parses the camera of a ViSP tracker configuration (`<conf><camera>` with `<u0>`, `<v0>`,
    /// `<px>`, `<py>`: a pinhole without distortion), for images of `width` × `height`.
    pub fn from_visp_tracker_xml(
        text: &str,
        file: &str,
        width: u32,
        height: u32,
    ) -> Result<Self, CalibrationError> {
        let field = field_error(file);
        let doc = xml_document(text, file, "conf")?;
        let root = doc.root_element();
        let cam =
            child(root, "camera").ok_or_else(|| field("<conf> <camera>", "missing".into()))?;
        let number = |tag: &str| xml_number(cam, &format!("<conf> <camera> <{tag}>"), tag, file);
        let camera = Camera::new(
            number("px")?,
            number("py")?,
            number("u0")?,
            number("v0")?,
            width,
            height,
        );
        check_camera(
            &camera,
            &Distortion::None,
            file,
            [
                "<conf> <camera>",
                "image width",
                "image height",
                "<conf> <camera>",
            ],
        )?;
        Ok(CalibratedCamera::pinhole(camera))
    }

    /// Parses a ROS `camera_info` YAML document, or OpenCV's FileStorage YAML with the same keys
    /// (`%YAML:1.0`, `!!opencv-matrix`); `file` labels the errors.
    ///
    /// ```
    /// use geometry::{CalibratedCamera, Distortion};
    ///
    /// let yaml = "image_width: 640
    /// image_height: 480
    /// camera_name: front
    /// camera_matrix:
    ///   rows: 3
    ///   cols: 3
    ///   data: [700.0, 0.0, 320.0, 0.0, 700.0, 240.0, 0.0, 0.0, 1.0]
    /// distortion_model: plumb_bob
    /// distortion_coefficients:
    ///   rows: 1
    ///   cols: 5
    ///   data: [-0.25, 0.06, 0.001, -0.0005, 0.0]
    /// ";
    /// let camera = CalibratedCamera::from_ros_yaml(yaml, "front.yaml").unwrap();
    /// assert_eq!(camera.camera.fx, 700.0);
    /// assert!(matches!(camera.distortion, Distortion::PlumbBob { k1, .. } if k1 == -0.25));
    /// // Errors name the file and the field.
    /// let e = CalibratedCamera::from_ros_yaml(&yaml.replace("640", "wide"), "front.yaml").unwrap_err();
    /// assert!(e.to_string().starts_with("front.yaml: image_width"), "{e}");
    /// ```
    pub fn from_ros_yaml(text: &str, file: &str) -> Result<Self, CalibrationError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let field = field_error(file);
        // OpenCV's FileStorage YAML (what OpenCV's calibration sample writes) has the same keys
        // under a `%YAML:1.0` line (not a valid YAML directive) with `!!opencv-matrix` tags, and
        // no distortion_model: its 4 or 5 coefficients are plumb_bob.
        let opencv = text.trim_start().starts_with("%YAML:");
        let cleaned;
        let text = if opencv {
            // Blank the directive line rather than drop it, so that error lines stay right.
            let start = text.find("%YAML:").unwrap_or(0);
            let end = text[start..].find('\n').map_or(text.len(), |i| start + i);
            cleaned = format!("{}{}", &text[..start], &text[end..]).replace("!!opencv-matrix", "");
            cleaned.as_str()
        } else {
            text
        };
        let de = serde_yaml_ng::Deserializer::from_str(text);
        let raw: RosCameraInfo = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner().to_string();
            // serde_yaml already starts its message with the path: say it once.
            let inner = match inner.strip_prefix(&format!("{path}: ")) {
                Some(rest) => rest.to_string(),
                None => inner,
            };
            if path == "." {
                CalibrationError::Syntax {
                    file: file.to_string(),
                    reason: inner,
                }
            } else {
                field(&path, inner)
            }
        })?;
        let k = &raw.camera_matrix;
        if (k.rows, k.cols, k.data.len()) != (3, 3, 9) {
            return Err(field(
                "camera_matrix",
                format!(
                    "must be 3×3 with 9 data values (got rows {}, cols {}, {} values)",
                    k.rows,
                    k.cols,
                    k.data.len()
                ),
            ));
        }
        let d = &k.data;
        if d.iter().any(|x| !x.is_finite()) {
            return Err(field("camera_matrix.data", "must be finite numbers".into()));
        }
        if d[1].abs() > 1e-9 * d[0].abs() || d[3] != 0.0 || d[6] != 0.0 || d[7] != 0.0 {
            return Err(field(
                "camera_matrix.data",
                "must be [fx, 0, cx, 0, fy, cy, 0, 0, 1] (skew is not supported)".into(),
            ));
        }
        if (d[8] - 1.0).abs() > 1e-12 {
            return Err(field(
                "camera_matrix.data",
                format!("the last element must be 1 (got {})", d[8]),
            ));
        }
        let camera = Camera::new(d[0], d[4], d[2], d[5], raw.image_width, raw.image_height);
        let model = match raw.distortion_model.as_deref() {
            Some(m) => m,
            None if opencv => "plumb_bob",
            None => "",
        };
        let coefficients = raw
            .distortion_coefficients
            .as_ref()
            .map(|m| m.data.as_slice())
            .unwrap_or(&[]);
        if coefficients.iter().any(|x| !x.is_finite()) {
            return Err(field(
                "distortion_coefficients.data",
                "must be finite numbers".into(),
            ));
        }
        let distortion = match model {
            "plumb_bob" => match coefficients {
                [] => Distortion::None,
                [k1, k2, p1, p2, rest @ ..] if rest.len() <= 1 => Distortion::PlumbBob {
                    k1: *k1,
                    k2: *k2,
                    p1: *p1,
                    p2: *p2,
                    k3: rest.first().copied().unwrap_or(0.0),
                },
                _ => {
                    return Err(field(
                        "distortion_coefficients.data",
                        format!(
                            "plumb_bob needs 4 or 5 coefficients [k1, k2, p1, p2, k3] (got {})",
                            coefficients.len()
                        ),
                    ))
                }
            },
            "" | "none" if coefficients.iter().all(|c| *c == 0.0) => Distortion::None,
            "" | "none" => {
                return Err(field(
                    "distortion_model",
                    "missing, but distortion_coefficients are not zero".into(),
                ))
            }
            other => {
                return Err(field(
                    "distortion_model",
                    format!("unsupported model {other:?} (supported: plumb_bob)"),
                ))
            }
        };
        check_camera(
            &camera,
            &distortion,
            file,
            [
                "camera_matrix.data",
                "image_width",
                "image_height",
                "distortion_coefficients.data",
            ],
        )?;
        Ok(CalibratedCamera {
            camera,
            distortion,
            name: raw.camera_name,
        })
    }

    /// Parses a ViSP XML camera file (`<root><camera>…`); `name` selects a camera by its
    /// `<name>`, else the first one is used. A `perspectiveProjWithDistortion` model is preferred
    /// over `perspectiveProjWithoutDistortion` when both are given.
    pub fn from_visp_xml(
        text: &str,
        file: &str,
        name: Option<&str>,
    ) -> Result<Self, CalibrationError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let field = field_error(file);
        let doc = xml_document(text, file, "root")?;
        let root = doc.root_element();
        let cameras: Vec<_> = root
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == "camera")
            .collect();
        let cam = match name {
            Some(n) => cameras
                .iter()
                .find(|c| child(**c, "name").map(text_of).as_deref() == Some(n)),
            None => cameras.first(),
        }
        .copied()
        .ok_or_else(|| match name {
            Some(n) => field("<camera>", format!("no camera named {n:?}")),
            None => field("<camera>", "no <camera> element".into()),
        })?;
        let number = |node: roxmltree::Node<'_, '_>, path: &str, tag: &str| {
            xml_number(node, &format!("{path}<{tag}>"), tag, file)
        };
        let size = |tag: &str| -> Result<u32, CalibrationError> {
            let x = number(cam, "<camera> ", tag)?;
            if x >= 1.0 && x <= u32::MAX as f64 && x.fract() == 0.0 {
                Ok(x as u32)
            } else {
                Err(field(
                    &format!("<camera> <{tag}>"),
                    format!("must be a positive integer (got {x})"),
                ))
            }
        };
        let (width, height) = (size("image_width")?, size("image_height")?);
        let models: Vec<_> = cam
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == "model")
            .collect();
        let model_type = |m: &roxmltree::Node<'_, '_>| child(*m, "type").map(text_of);
        let with = models
            .iter()
            .find(|m| model_type(m).as_deref() == Some("perspectiveProjWithDistortion"));
        let without = models
            .iter()
            .find(|m| model_type(m).as_deref() == Some("perspectiveProjWithoutDistortion"));
        let (model, distorted) = match (with, without) {
            (Some(m), _) => (*m, true),
            (None, Some(m)) => (*m, false),
            (None, None) => {
                let found: Vec<String> = models.iter().filter_map(model_type).collect();
                return Err(field(
                    "<camera> <model> <type>",
                    format!(
                        "need perspectiveProjWithoutDistortion or perspectiveProjWithDistortion (found {found:?})"
                    ),
                ));
            }
        };
        let path = "<camera> <model> ";
        let camera = Camera::new(
            number(model, path, "px")?,
            number(model, path, "py")?,
            number(model, path, "u0")?,
            number(model, path, "v0")?,
            width,
            height,
        );
        let distortion = if distorted {
            Distortion::Visp {
                kud: number(model, path, "kud")?,
                kdu: number(model, path, "kdu")?,
            }
        } else {
            Distortion::None
        };
        check_camera(
            &camera,
            &distortion,
            file,
            [
                "<camera> <model>",
                "<image_width>",
                "<image_height>",
                "<camera> <model>",
            ],
        )?;
        Ok(CalibratedCamera {
            camera,
            distortion,
            name: child(cam, "name").map(text_of),
        })
    }
}

/// The XML document `text` of `file`, whose document element must be `<root_tag>`.
fn xml_document<'a>(
    text: &'a str,
    file: &str,
    root_tag: &str,
) -> Result<roxmltree::Document<'a>, CalibrationError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| CalibrationError::Syntax {
        file: file.to_string(),
        reason: format!("XML error: {e}"),
    })?;
    let found = doc.root_element().tag_name().name();
    if found != root_tag {
        return Err(CalibrationError::Field {
            file: file.to_string(),
            field: format!("<{root_tag}>"),
            reason: format!("the document element is <{found}>"),
        });
    }
    Ok(doc)
}

/// The text of `path` as a file name, and the file's contents.
fn read_text(path: &Path) -> Result<(String, String), CalibrationError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| CalibrationError::Read {
        file: file.clone(),
        reason: match e.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            std::io::ErrorKind::InvalidData => "not a UTF-8 text file".to_string(),
            std::io::ErrorKind::IsADirectory => "is a directory".to_string(),
            kind => kind.to_string(),
        },
    })?;
    // A UTF-8 byte-order mark (Windows editors write one) is not part of the document.
    let text = match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    };
    Ok((file, text))
}

/// The finite number in the child `tag` of `node` (`field` names it in errors).
fn xml_number(
    node: roxmltree::Node<'_, '_>,
    field: &str,
    tag: &str,
    file: &str,
) -> Result<f64, CalibrationError> {
    let error = |reason: String| CalibrationError::Field {
        file: file.to_string(),
        field: field.to_string(),
        reason,
    };
    let element = child(node, tag).ok_or_else(|| error("missing".into()))?;
    let t = text_of(element);
    t.parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| error(format!("not a finite number: {t:?}")))
}

/// The first child element of `node` named `tag`.
fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == tag)
}

fn text_of(node: roxmltree::Node<'_, '_>) -> String {
    node.text().unwrap_or("").trim().to_string()
}

/// The camera and its distortion in range ([`Camera::validate`], [`Distortion::validate`]):
/// `fields` say where the intrinsics, the width, the height and the distortion are in the file.
fn check_camera(
    camera: &Camera,
    distortion: &Distortion,
    file: &str,
    fields: [&str; 4],
) -> Result<(), CalibrationError> {
    let error = |field: String, reason: String| CalibrationError::Field {
        file: file.to_string(),
        field,
        reason,
    };
    camera.validate().map_err(|e| match e.field {
        "width" => error(fields[1].to_string(), e.reason),
        "height" => error(fields[2].to_string(), e.reason),
        // ViSP's files name the intrinsics px, py, u0, v0, each in its own element.
        intrinsic if fields[0].starts_with('<') => {
            let tag = match intrinsic {
                "fx" => "px",
                "fy" => "py",
                "cx" => "u0",
                _ => "v0",
            };
            error(format!("{} <{tag}>", fields[0]), e.reason)
        }
        intrinsic => error(format!("{}: {intrinsic}", fields[0]), e.reason),
    })?;
    distortion
        .validate()
        .map_err(|e| error(fields[3].to_string(), e.to_string()))
}

#[derive(Deserialize)]
struct RosMatrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

/// The fields of a ROS `camera_info` file that matter here (rectification and projection
/// matrices, present in every file, are for stereo rectification and are ignored).
#[derive(Deserialize)]
struct RosCameraInfo {
    image_width: u32,
    image_height: u32,
    #[serde(default)]
    camera_name: Option<String>,
    camera_matrix: RosMatrix,
    #[serde(default)]
    distortion_model: Option<String>,
    #[serde(default)]
    distortion_coefficients: Option<RosMatrix>,
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod fuzz;
