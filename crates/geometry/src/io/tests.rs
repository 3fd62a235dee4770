use super::*;
use nalgebra::Vector2;

/// A ROS camera_info file with plumb_bob distortion (shared with the Python module's tests).
pub(super) const ROS: &str = include_str!("fixtures/camera_info.yaml");

/// A ViSP camera file: two cameras, the first with both models (shared with the Python tests).
pub(super) const VISP: &str = include_str!("fixtures/visp_camera.xml");

/// What OpenCV's calibration sample writes (cv::FileStorage).
const OPENCV: &str = "%YAML:1.0
---
calibration_time: \"Sun 13 Dec 2026\"
nr_of_frames: 25
image_width: 1280
image_height: 720
flags: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 9.1e+02, 0., 6.4e+02, 0., 9.2e+02, 3.6e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.1, 0.05, 1.0e-3, -2.0e-3, 0.01 ]
avg_reprojection_error: 0.21
";

/// ROS camera_info and OpenCV FileStorage YAML: the same keys, read by one reader.
#[test]
fn reads_ros_camera_info_and_opencv_filestorage_yaml() {
    let cases = [
        (
            ROS,
            Camera::new(700.5, 702.0, 321.25, 239.5, 640, 480),
            [-0.25, 0.08, 0.001, -0.0005, 0.0],
            Some("narrow_stereo"),
        ),
        (
            OPENCV,
            Camera::new(910.0, 920.0, 640.0, 360.0, 1280, 720),
            [-0.1, 0.05, 1e-3, -2e-3, 0.01],
            None,
        ),
    ];
    for (text, camera, [k1, k2, p1, p2, k3], name) in cases {
        let c = CalibratedCamera::from_ros_yaml(text, "cam.yaml").unwrap();
        assert_eq!(c.camera, camera);
        assert_eq!(c.distortion, Distortion::PlumbBob { k1, k2, p1, p2, k3 });
        assert_eq!(c.name.as_deref(), name);
    }
}

#[test]
fn reads_visp_xml_preferring_the_distorted_model() {
    let c = CalibratedCamera::from_visp_xml(VISP, "cam.xml", None).unwrap();
    assert_eq!(c.camera, Camera::new(590.0, 591.0, 321.0, 241.0, 640, 480));
    assert_eq!(
        c.distortion,
        Distortion::Visp {
            kud: -0.1,
            kdu: 0.105
        }
    );
    let o = CalibratedCamera::from_visp_xml(VISP, "cam.xml", Some("Other")).unwrap();
    assert_eq!(o.camera, Camera::new(300.0, 300.0, 160.0, 120.0, 320, 240));
    assert!(o.distortion.is_none());
}

#[test]
fn visp_undistortion_is_visps_kdu_formula() {
    let c = CalibratedCamera::from_visp_xml(VISP, "cam.xml", None).unwrap();
    let (u, v) = (500.0, 100.0);
    let m = c.normalize(&Vector2::new(u, v)).unwrap();
    let (xd, yd) = ((u - 321.0) / 590.0, (v - 241.0) / 591.0);
    let r2 = xd * xd + yd * yd;
    assert!((m.x - xd * (1.0 + 0.105 * r2)).abs() < 1e-15);
    assert!((m.y - yd * (1.0 + 0.105 * r2)).abs() < 1e-15);
}

#[test]
fn errors_name_the_file_and_the_field() {
    let ros = |from: &str, to: &str| {
        CalibratedCamera::from_ros_yaml(&ROS.replace(from, to), "cam.yaml")
            .unwrap_err()
            .to_string()
    };
    // (the edit, how the error starts, what it says)
    let cases = [
        (
            ros("image_width: 640", "image_width: wide"),
            "cam.yaml: image_width: invalid type",
        ),
        (
            ros("data: [700.5, 0, 321.25", "data: [700.5, 3, 321.25"),
            "cam.yaml: camera_matrix.data: ",
        ),
        (
            ros("plumb_bob", "equidistant"),
            "cam.yaml: distortion_model: unsupported model \"equidistant\"",
        ),
        (
            ros(
                "  data: [-0.25, 0.08, 0.001, -0.0005, 0.0]",
                "  data: [1, 2]",
            ),
            "cam.yaml: distortion_coefficients.data: plumb_bob needs",
        ),
    ];
    for (error, start) in cases {
        assert!(error.starts_with(start), "{error}");
    }
    let s = CalibratedCamera::from_ros_yaml("a: [", "cam.yaml")
        .unwrap_err()
        .to_string();
    assert!(s.starts_with("cam.yaml: ") && !s.contains('\n'), "{s}");

    let visp = |text: &str, name: Option<&str>| {
        CalibratedCamera::from_visp_xml(text, "cam.xml", name)
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        visp(&VISP.replace("<px>590.0</px>", "<px>abc</px>"), None),
        "cam.xml: <camera> <model> <px>: not a finite number: \"abc\""
    );
    assert_eq!(
        visp(&VISP.replace("<kdu>0.105</kdu>", ""), None),
        "cam.xml: <camera> <model> <kdu>: missing"
    );
    let s = visp("<root><camera>", None);
    assert!(s.starts_with("cam.xml: XML error"), "{s}");
    assert_eq!(
        visp(VISP, Some("Nope")),
        "cam.xml: <camera>: no camera named \"Nope\""
    );
}

#[test]
fn load_picks_the_format_and_reports_missing_files() {
    let dir = std::env::temp_dir().join(format!("calib-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (y, x) = (dir.join("c.yaml"), dir.join("c.xml"));
    std::fs::write(&y, ROS).unwrap();
    std::fs::write(&x, VISP).unwrap();
    assert_eq!(CalibratedCamera::load(&y).unwrap().camera.fx, 700.5);
    assert_eq!(CalibratedCamera::load(&x).unwrap().camera.fx, 590.0);
    let e = CalibratedCamera::load(dir.join("none.yaml")).unwrap_err();
    assert!(e.to_string().ends_with("none.yaml: no such file"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// ViSP's model-based tracker configuration (as `mbt/cube.xml` of visp-images-data) holds the
/// intrinsics without an image size: the images give it; a file with a size must match them.
#[test]
fn reads_visp_tracker_configs_with_the_image_size() {
    let dir = std::env::temp_dir().join(format!("calib-conf-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let conf = dir.join("cube.xml");
    std::fs::write(
        &conf,
        "<?xml version=\"1.0\"?>\n<conf>\n  <klt><window_size>5</window_size></klt>\n  <camera>\n    \
         <u0>338.7</u0> \n    <v0>234.5</v0>\n    <px>547.7</px>\n    <py>542.1</py>\n  </camera>\n</conf>\n",
    )
    .unwrap();
    let c = CalibratedCamera::load_for_images(&conf, 640, 480).unwrap();
    assert_eq!(
        (c.camera.fx, c.camera.fy, c.camera.cx, c.camera.cy),
        (547.7, 542.1, 338.7, 234.5)
    );
    assert_eq!((c.camera.width, c.camera.height), (640, 480));
    assert_eq!(c.distortion, Distortion::None);
    // without the image size it is not a camera file load() can read
    assert!(CalibratedCamera::load(&conf).is_err());
    // a camera file with a size must fit the images
    let x = dir.join("c.xml");
    std::fs::write(&x, VISP).unwrap();
    assert!(CalibratedCamera::load_for_images(&x, 640, 480).is_ok());
    // (file, its text, the images' size, how the error ends)
    let bad = [
        (
            &x,
            VISP,
            (384, 288),
            "c.xml: image size: the camera is 640x480, the images are 384x288",
        ),
        (
            &conf,
            "<conf><camera><u0>1</u0><v0>2</v0><px>0</px><py>5</py></camera></conf>",
            (640, 480),
            "cube.xml: <conf> <camera> <px>: must be in (0, 1000000] (got 0)",
        ),
        (
            &conf,
            "<conf><camera><u0>1</u0><v0>2</v0><px>5</px></camera></conf>",
            (640, 480),
            "cube.xml: <conf> <camera> <py>: missing",
        ),
    ];
    for (file, text, (width, height), expected) in bad {
        std::fs::write(file, text).unwrap();
        let e = CalibratedCamera::load_for_images(file, width, height)
            .unwrap_err()
            .to_string();
        assert!(e.ends_with(expected), "{e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Issue 16, rows 11 and 13: a file saved with a byte-order mark is read, and bounds are one
/// clean line that says the field once, with huge numbers in `{:e}` form.
#[test]
fn reads_a_byte_order_mark_and_bounds_every_number() {
    let with_bom = format!("\u{feff}{ROS}");
    let c = CalibratedCamera::from_ros_yaml(&with_bom, "bom.yaml").unwrap();
    assert_eq!((c.camera.width, c.camera.fx), (640, 700.5));
    let c = CalibratedCamera::from_visp_xml(&format!("\u{feff}{VISP}"), "bom.xml", None).unwrap();
    assert_eq!(c.camera.width, 640);
    let cases = [
        (
            ROS.replace("data: [700.5, 0, 321.25", "data: [1e308, 0, 321.25"),
            "cam.yaml: camera_matrix.data: fx: must be in (0, 1000000] (got 1e308)",
        ),
        (
            ROS.replace("image_width: 640", "image_width: 4294967295"),
            "cam.yaml: image_width: must be in [1, 16384] (got 4294967295)",
        ),
        (
            ROS.replace("[-0.25, 0.08,", "[-1e300, 0.08,"),
            "cam.yaml: distortion_coefficients.data: distortion.coefficients[0] (k1): must be in [-1000, 1000] (got -1e300)",
        ),
    ];
    for (text, expected) in cases {
        let e = CalibratedCamera::from_ros_yaml(&text, "cam.yaml").unwrap_err();
        assert_eq!(e.to_string(), expected);
    }
}
