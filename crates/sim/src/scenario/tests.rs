//! Scenario loading: the built-ins, and one test per validation error, each asserting that the
//! message is one line naming the file and the field.

use super::error::field_label;
use super::*;
use servo::TrifocalParams;

const FILE: &str = "case.toml";

fn base() -> String {
    Scenario::builtin_text("general-motion")
        .expect("built-in")
        .to_string()
}

/// The base scenario with `from` replaced by `to` (which must occur).
fn edited(from: &str, to: &str) -> String {
    let text = base();
    assert!(text.contains(from), "base scenario has no `{from}`");
    text.replacen(from, to, 1)
}

/// [`error_of`] the base scenario with `from` replaced by `to`.
fn reject(from: &str, to: &str, field: &str) -> String {
    error_of(&edited(from, to), field)
}

/// The base scenario with `table` appended: an error naming `field`.
fn with_table(table: &str, field: &str) -> String {
    error_of(&format!("{}\n{table}", base()), field)
}

/// Loads `text`, expects an error and checks it is one line naming the file and `field`.
fn error_of(text: &str, field: &str) -> String {
    let err = Scenario::from_toml_str(text, FILE).expect_err("scenario should be rejected");
    let msg = err.to_string();
    assert!(!msg.contains('\n'), "not one line: {msg}");
    assert!(
        msg.starts_with(&format!("{FILE}: ")),
        "does not name the file: {msg}"
    );
    assert!(msg.contains(field), "does not name `{field}`: {msg}");
    msg
}

#[test]
fn builtins_load_and_match_the_shared_files() {
    for name in Scenario::builtin_names() {
        let s = Scenario::builtin(name).expect("built-in loads");
        assert_eq!(s.name, name);
        let table1 = Scenario::table1_names().contains(&name);
        assert_eq!(s.points.len(), if table1 { 9 } else { 25 });
        assert_eq!(s.servo.max_iterations, 1500);
        assert_eq!(s.servo.dt, 0.033);
        assert!(s.servo.stop_on_leave);
        assert_eq!(
            s.noise,
            NoiseSettings {
                pixel_sigma: PixelSigma::ZERO,
                seed: 1
            }
        );
        assert_eq!(s.methods.trifocal, TrifocalParams::default());
        assert_eq!(s.camera, Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480));
    }
    assert_eq!(
        Scenario::default_builtin().expect("default").name,
        "general-motion"
    );
    assert!(matches!(
        Scenario::builtin("nope"),
        Err(ScenarioError::UnknownBuiltin { .. })
    ));
}

#[test]
fn initial_pose_is_desired_from_initial_in_degrees() {
    let s = Scenario::builtin("general-motion").expect("built-in");
    let (t, tu) = s.initial_t_thetau_deg();
    assert!((t - Vec3::new(0.259995, -0.75126, 0.252607)).norm() < 1e-12);
    assert!((tu - Vec3::new(-31.0, -24.0, -27.0)).norm() < 1e-9);
    // X_d = R X_i + t: the initial camera centre (X_i = 0) is at t in Fd.
    assert_eq!(s.desired_from_initial.transform(&Vec3::zeros()), t);
}

#[test]
fn optional_tables_are_read() {
    let text = format!(
        "{}\n[noise]\npixel_sigma = 0.5\nseed = 7\n\n[trifocal]\nk1 = 0.3\n\n[trifocal.reference]\ndt_star_factor = -0.25\n",
        edited("max_iterations = 1500", "max_iterations = 10\nstop_on_leave = false")
    );
    let s = Scenario::from_toml_str(&text, FILE).expect("valid");
    assert_eq!(
        s.noise,
        NoiseSettings {
            pixel_sigma: PixelSigma::new(0.5).unwrap(),
            seed: 7
        }
    );
    assert_eq!(s.methods.trifocal.k1, 0.3);
    assert_eq!(s.methods.trifocal.k2, TrifocalParams::default().k2);
    assert_eq!(s.methods.trifocal.reference.dt_star_factor, -0.25);
    assert_eq!(s.servo.max_iterations, 10);
    assert!(!s.servo.stop_on_leave);
}

/// `[trifocal.reference] two_view`: `linear` (the paper's) unless `refined` is asked for; any
/// other value is a one-line error naming the field and the two choices.
#[test]
fn the_two_view_estimator_is_read() {
    let s = Scenario::from_toml_str(&base(), FILE).expect("valid");
    let linear = servo::TwoViewEstimator::Linear;
    assert_eq!(s.methods.trifocal.reference.two_view, linear);
    let text = format!("{}\n[trifocal.reference]\ntwo_view = \"refined\"\n", base());
    let s = Scenario::from_toml_str(&text, FILE).expect("valid");
    let refined = servo::TwoViewEstimator::Refined;
    assert_eq!(s.methods.trifocal.reference.two_view, refined);
    let msg = error_of(
        &format!("{}\n[trifocal.reference]\ntwo_view = \"sampson\"\n", base()),
        "[trifocal.reference] two_view",
    );
    assert!(msg.contains("linear") && msg.contains("refined"), "{msg}");
}

#[test]
fn missing_field() {
    let msg = reject("fx = 700.0\n", "", "[camera] fx");
    assert!(msg.contains("missing"), "{msg}");
    reject("description = ", "# description = ", "description");
    reject("dt = 0.033\n", "", "[servo] dt");
}

#[test]
fn missing_table() {
    let text = base();
    let cut = text.find("[servo]").expect("servo table");
    let msg = error_of(&text[..cut], "[servo]");
    assert!(msg.contains("missing table"), "{msg}");
}

#[test]
fn mistyped_field_name() {
    let msg = reject("fx = 700.0", "fxx = 700.0", "[camera] fxx");
    assert!(msg.contains("unknown field") && msg.contains("fy"), "{msg}");
    reject("max_iterations", "max_iteration", "[servo] max_iteration");
    reject("name = ", "nmae = ", "nmae");
    with_table("[trifocal]\nk4 = 1.0\n", "[trifocal] k4");
    with_table(
        "[trifocal.reference]\nfactor = 1.0\n",
        "[trifocal.reference] factor",
    );
    with_table("[noise]\nsigma = 1.0\n", "[noise] sigma");
    with_table("[extra]\nx = 1\n", "extra");
}

#[test]
fn wrong_type() {
    let msg = reject("fx = 700.0", "fx = \"700\"", "[camera] fx");
    assert!(msg.contains("invalid type"), "{msg}");
    reject("width = 640", "width = 640.5", "[camera] width");
    reject(
        "max_iterations = 1500",
        "max_iterations = \"many\"",
        "[servo] max_iterations",
    );
    reject(
        "[0.15, 0.15, 1.05],",
        "[0.15, \"a\", 1.05],",
        "[scene] points[8][1]",
    );
    with_table("[servo.x]\n", "[servo] x");
    with_table("[noise]\nseed = -3\n", "[noise] seed");
    with_table("[trifocal]\nwarm_start = 1\n", "[trifocal] warm_start");
}

#[test]
fn non_finite_numbers() {
    reject("fx = 700.0", "fx = inf", "[camera] fx");
    reject("cy = 240.0", "cy = nan", "[camera] cy");
    reject("dt = 0.033", "dt = +inf", "[servo] dt");
    reject("t = [0.259995", "t = [nan", "[initial] t");
    reject(
        "thetau_deg = [-31.0",
        "thetau_deg = [-inf",
        "[initial] thetau_deg",
    );
    reject("[0.0, 0.0, 0.75]", "[0.0, inf, 0.75]", "[scene] points[4]");
    with_table("[noise]\npixel_sigma = nan\n", "[noise] pixel_sigma");
    with_table("[trifocal]\nk1 = inf\n", "[trifocal] k1");
}

#[test]
fn focal_length_must_be_positive() {
    let msg = reject("fx = 700.0", "fx = 0.0", "[camera] fx");
    assert_eq!(
        msg,
        "case.toml: [camera] fx: must be in (0, 1000000] (got 0)"
    );
    reject("fy = 700.0", "fy = -700.0", "[camera] fy");
}

#[test]
fn image_size_must_be_positive() {
    reject("width = 640", "width = 0", "[camera] width");
    reject("height = 480", "height = -480", "[camera] height");
}

#[test]
fn dt_must_be_positive() {
    reject("dt = 0.033", "dt = 0.0", "[servo] dt");
    reject("dt = 0.033", "dt = -0.033", "[servo] dt");
}

#[test]
fn max_iterations_must_be_positive() {
    let msg = reject(
        "max_iterations = 1500",
        "max_iterations = 0",
        "[servo] max_iterations",
    );
    assert!(msg.contains("got 0"), "{msg}");
    reject(
        "max_iterations = 1500",
        "max_iterations = -1",
        "[servo] max_iterations",
    );
    reject(
        "max_iterations = 1500",
        "max_iterations = 100000000",
        "[servo] max_iterations",
    );
}

#[test]
fn at_least_seven_points() {
    let text = base();
    let start = text.find("[0.15, 0.0, 0.9],").expect("point 5");
    let end = text.find("]\n\n[servo]").expect("end of points");
    let msg = error_of(
        &format!("{}{}", &text[..start], &text[end..]),
        "[scene] points",
    );
    assert!(msg.contains("at least 7") && msg.contains("got 5"), "{msg}");
}

#[test]
fn four_coplanar_points_are_enough() {
    // the four corners of a square on the plane z = 0.9 m (an AprilTag): accepted
    let text = base();
    let start = text.find("points = [").expect("points");
    let end = text.find("]\n\n[servo]").expect("end of points");
    let square = "points = [\n  [-0.05, -0.05, 0.9],\n  [0.05, -0.05, 0.9],\n  [0.05, 0.05, 0.9],\n  [-0.05, 0.05, 0.9],\n";
    let s = Scenario::from_toml_str(
        &format!("{}{square}{}", &text[..start], &text[end..]),
        "tag.toml",
    );
    assert_eq!(s.expect("four coplanar points").points.len(), 4);
    // off the plane by 1 cm: refused
    let bent = square.replace("[-0.05, 0.05, 0.9]", "[-0.05, 0.05, 0.91]");
    let msg = error_of(
        &format!("{}{bent}{}", &text[..start], &text[end..]),
        "[scene] points",
    );
    assert!(
        msg.contains("or 4 on one plane") && msg.contains("got 4"),
        "{msg}"
    );
}

#[test]
fn point_must_be_three_numbers() {
    let msg = reject("[0.0, 0.0, 0.75]", "[0.0, 0.75]", "[scene] points[4]");
    assert!(msg.contains("3 numbers"), "{msg}");
    reject(
        "[0.0, 0.0, 0.75]",
        "[0.0, 0.0, 0.75, 1.0]",
        "[scene] points[4]",
    );
    reject("[0.0, 0.0, 0.75]", "0.75", "[scene] points[4]");
    reject(
        "t = [0.259995, -0.75126, 0.252607]",
        "t = [0.1]",
        "[initial] t",
    );
}

#[test]
fn coincident_points() {
    let msg = reject("[0.15, 0.0, 0.9]", "[0.0, 0.0, 0.75]", "[scene] points[5]");
    assert!(msg.contains("coincides with points[4]"), "{msg}");
}

#[test]
fn point_behind_the_desired_camera() {
    let msg = reject("[0.0, 0.0, 0.75]", "[0.0, 0.0, -0.75]", "[scene] points[4]");
    assert!(msg.contains("behind the desired camera"), "{msg}");
    reject("[0.0, 0.0, 0.75]", "[0.0, 0.0, 0.0]", "[scene] points[4]");
}

#[test]
fn point_behind_the_initial_camera() {
    // The initial camera 2 m in front of the desired one, looking the same way: every point
    // (depths 0.75 to 1.05 m in Fd) is behind it.
    let text = edited("t = [0.259995, -0.75126, 0.252607]", "t = [0.0, 0.0, 2.0]");
    let msg = error_of(&text, "[initial]");
    assert!(msg.contains("behind the initial camera"), "{msg}");
}

#[test]
fn trifocal_parameters_are_validated() {
    with_table("[trifocal]\nk1 = -1.0\n", "[trifocal] k1");
}

#[test]
fn trifocal_fov_table_is_read_and_validated() {
    let text = format!(
        "{}\n[trifocal-fov]\nmargin_px = 35.0\nplacement = \"reference\"\n",
        base()
    );
    let s = Scenario::from_toml_str(&text, FILE).expect("valid");
    assert_eq!(s.methods.trifocal_fov.margin_px, 35.0);
    assert_eq!(
        s.methods.trifocal_fov.placement,
        servo::FovPlacement::Reference
    );
    assert_eq!(
        s.methods.trifocal_fov.lookahead,
        servo::TrifocalFovParams::default().lookahead
    );
    for (line, field) in [
        ("lookahead = 0.0", "[trifocal-fov] lookahead"),
        ("margin_px = -1.0", "[trifocal-fov] margin_px"),
        ("placement = \"nowhere\"", "[trifocal-fov] placement"),
        ("lookahed = 0.1", "[trifocal-fov] lookahed"),
    ] {
        error_of(&format!("{}\n[trifocal-fov]\n{line}\n", base()), field);
    }
}

#[test]
fn negative_noise() {
    with_table("[noise]\npixel_sigma = -1.0\n", "[noise] pixel_sigma");
}

#[test]
fn empty_name() {
    reject("name = \"general-motion\"", "name = \" \"", "name");
}

#[test]
fn toml_syntax_error_reports_the_line() {
    let text = edited("fy = 700.0", "fy = = 700.0");
    let err = Scenario::from_toml_str(&text, FILE).expect_err("syntax error");
    let line = text
        .lines()
        .position(|l| l.starts_with("fy = ="))
        .expect("line")
        + 1;
    assert!(
        matches!(&err, ScenarioError::Syntax { line: l, .. } if *l == line),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        !msg.contains('\n') && msg.starts_with("case.toml: TOML syntax error at line "),
        "{msg}"
    );
    // a duplicated key is a syntax error too
    let dup = edited("fy = 700.0", "fy = 700.0\nfy = 700.0");
    assert!(matches!(
        Scenario::from_toml_str(&dup, FILE),
        Err(ScenarioError::Syntax { .. })
    ));
}

#[test]
fn garbage_text_is_a_syntax_error() {
    let err = Scenario::from_toml_str("\u{0}\u{1}\u{2}garbage", FILE).expect_err("garbage");
    assert!(matches!(err, ScenarioError::Syntax { .. }), "{err:?}");
    assert!(!err.to_string().contains('\n'));
}

fn temp_file(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("trifocal-sim-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write temp file");
    path
}

#[test]
fn non_utf8_file() {
    let path = temp_file("binary.toml", &[0x4e, 0x61, 0xff, 0xfe, 0x00, 0x80, 0x0a]);
    let err = Scenario::load(&path).expect_err("binary");
    assert!(
        matches!(
            err,
            ScenarioError::NotUtf8 {
                offset: 2,
                line: 1,
                ..
            }
        ),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("binary.toml") && msg.contains("UTF-8") && !msg.contains('\n'),
        "{msg}"
    );
}

#[test]
fn file_not_found() {
    let err = Scenario::load("/nonexistent/dir/missing.toml").expect_err("missing");
    assert_eq!(
        err.to_string(),
        "/nonexistent/dir/missing.toml: file not found"
    );
}

#[test]
fn load_reads_a_file() {
    let path = temp_file("ok.toml", base().as_bytes());
    let s = Scenario::load(&path).expect("valid file");
    assert_eq!(s, Scenario::builtin("general-motion").expect("built-in"));
    assert_eq!(Scenario::from_path_or_builtin(&path).expect("path"), s);
}

#[test]
fn path_or_builtin() {
    let s = Scenario::from_path_or_builtin(Path::new("large-rotation")).expect("built-in");
    assert_eq!(s.name, "large-rotation");
    let err = Scenario::from_path_or_builtin(Path::new("no-such-case")).expect_err("unknown");
    assert!(
        err.to_string()
            .contains("not a built-in scenario (built-ins: general-motion"),
        "{err}"
    );
    let err = Scenario::from_path_or_builtin(Path::new("missing.toml")).expect_err("missing file");
    assert_eq!(err.to_string(), "missing.toml: file not found");
}

#[test]
fn field_labels() {
    let k = |v: &[&str]| field_label(&v.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    assert_eq!(k(&["camera", "fx"]), "[camera] fx");
    assert_eq!(k(&["camera"]), "[camera]");
    assert_eq!(k(&["trifocal", "reference"]), "[trifocal.reference]");
    assert_eq!(
        k(&["trifocal", "reference", "dt_star"]),
        "[trifocal.reference] dt_star"
    );
    assert_eq!(k(&["scene", "points[2][1]"]), "[scene] points[2][1]");
    assert_eq!(k(&["name"]), "name");
    assert_eq!(k(&[]), "(document)");
}

const CAMERA_BLOCK: &str =
    "[camera]\nwidth = 640\nheight = 480\nfx = 700.0\nfy = 700.0\ncx = 320.0\ncy = 240.0\n";

#[test]
fn camera_from_a_calibration_file_beside_the_scenario() {
    let xml = "<?xml version=\"1.0\"?><root><camera><name>c</name><image_width>800</image_width>\
               <image_height>600</image_height><model><type>perspectiveProjWithoutDistortion</type>\
               <px>810</px><py>812</py><u0>401</u0><v0>299</v0></model></camera></root>";
    temp_file("cam.xml", xml.as_bytes());
    let path = temp_file(
        "with-camera-file.toml",
        edited(CAMERA_BLOCK, "[camera]\nfile = \"cam.xml\"\n").as_bytes(),
    );
    let s = Scenario::load(&path).unwrap();
    assert_eq!(s.camera, Camera::new(810.0, 812.0, 401.0, 299.0, 800, 600));
}

#[test]
fn camera_file_errors_name_the_field() {
    let msg = reject(
        CAMERA_BLOCK,
        "[camera]\nfile = \"no-such-camera.yaml\"\n",
        "[camera] file",
    );
    assert!(msg.contains("no-such-camera.yaml: no such file"), "{msg}");
    let msg = reject(
        CAMERA_BLOCK,
        "[camera]\nfile = \"c.yaml\"\nfx = 700.0\n",
        "[camera] fx",
    );
    assert!(msg.contains("either `file` or the intrinsics"), "{msg}");
    let msg = reject("fy = 700.0\n", "", "[camera] fy");
    assert!(msg.contains("missing"), "{msg}");
}
