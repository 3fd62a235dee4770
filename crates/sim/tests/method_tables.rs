//! The comparison methods' scenario tables (`[ibvs]`, `[pbvs]`, `[all-tensor]`, `[tensor-pbvs]`,
//! `["2.5d"]`, `[homography]`) and the image loop's (`[render]`, `[tracker]`, the boxes):
//! parsed into the scenario, defaults when absent, and one-line errors that name the table and
//! the field.

use servo::{DepthMode, Method};
use sim::{RunOptions, Scenario, ScenarioError, Session};

fn with_tables(extra: &str) -> Result<Scenario, ScenarioError> {
    let base = Scenario::builtin_text("general-motion").unwrap();
    Scenario::from_toml_str(&format!("{base}\n{extra}"), "test.toml")
}

fn error_of(extra: &str) -> String {
    with_tables(extra).unwrap_err().to_string()
}

#[test]
fn tables_are_read() {
    let s = with_tables(
        r#"
[ibvs]
lambda = 0.7
depth = "mean"

[pbvs]
lambda = 0.3

[all-tensor]
d_star = 0.5

[all-tensor.reference]
dt_star_factor = -0.4

[tensor-pbvs]
d_star = 0.6

["2.5d"]
lambda = 0.2

[homography]
lambda_w = 0.1
"#,
    )
    .unwrap();
    let m = &s.methods;
    assert_eq!(m.ibvs.lambda, 0.7);
    assert_eq!(m.ibvs.depth, DepthMode::Mean);
    assert_eq!(m.pbvs.lambda, 0.3);
    assert_eq!(m.all_tensor.d_star, 0.5);
    assert_eq!(m.all_tensor.reference.dt_star_factor, -0.4);
    assert_eq!(m.tensor_pbvs.d_star, 0.6);
    assert_eq!(m.two_half_d.lambda, 0.2);
    assert_eq!(m.homography.lambda_w, 0.1);
    assert_eq!(m.homography.lambda, 0.5);
}

#[test]
fn defaults_when_absent() {
    let s = with_tables("").unwrap();
    assert_eq!(s.methods.ibvs.lambda, 0.5);
    assert_eq!(s.methods.ibvs.depth, DepthMode::Current);
    assert_eq!(s.methods.all_tensor.d_star, 0.4);
    assert_eq!(s.methods.tensor_pbvs.d_star, 0.4);
}

#[test]
fn bad_values_name_the_table_and_field() {
    let cases = [
        (
            "[ibvs]\nlambda = 0.0",
            "test.toml: [ibvs] lambda: must be in (0, 1000000] (got 0)",
        ),
        ("[pbvs]\nlambda = -1.0", "test.toml: [pbvs] lambda:"),
        (
            "[all-tensor]\nd_star = 0.0",
            "test.toml: [all-tensor] d_star:",
        ),
        (
            "[tensor-pbvs]\nstop_error = -1.0",
            "test.toml: [tensor-pbvs] stop_error:",
        ),
        ("[\"2.5d\"]\nlambda = nan", "test.toml: [2.5d] lambda:"),
        (
            "[homography]\nlambda_w = 0.0",
            "test.toml: [homography] lambda_w:",
        ),
        (
            "[ibvs]\ndepth = \"true\"",
            "test.toml: [ibvs] depth: unknown variant true, expected one of current, desired, mean",
        ),
        (
            "[ibvs]\ngain = 1.0",
            "test.toml: [ibvs] gain: unknown field",
        ),
        (
            "[\"2.5d\"]\nlamda = 1.0",
            "test.toml: [2.5d] lamda: unknown field",
        ),
        (
            "[all-tensor.reference]\nbogus = 1",
            "test.toml: [all-tensor.reference] bogus: unknown field",
        ),
    ];
    for (extra, expected) in cases {
        let e = error_of(extra);
        assert!(
            e.starts_with(expected),
            "{extra:?}: got {e:?}, expected {expected:?}…"
        );
        assert!(!e.contains('\n'), "{e:?}");
    }
    // A table given as a value.
    let base = Scenario::builtin_text("general-motion").unwrap();
    let e = Scenario::from_toml_str(&format!("ibvs = 3\n{base}"), "test.toml").unwrap_err();
    assert!(e.to_string().starts_with("test.toml: [ibvs]: "), "{e}");
}

/// Every method builds from every built-in scenario (the registry's names round-trip).
#[test]
fn every_method_builds_from_every_builtin() {
    for name in Scenario::builtin_names() {
        let s = Scenario::builtin(name).unwrap();
        let session = Session::new(&s, RunOptions::from_scenario(&s));
        for &m in Method::ALL {
            assert_eq!(Method::from_name(m.name()), Ok(m));
            assert_eq!(
                serde_json::to_string(&m).unwrap(),
                format!("\"{}\"", m.name())
            );
            let c = session.build_controller(m).unwrap();
            assert_eq!(c.name(), m.name());
        }
    }
    assert!(Method::from_name("visp")
        .unwrap_err()
        .to_string()
        .contains("2.5d"));
}

#[test]
fn render_and_tracker_tables_are_read_and_checked() {
    let s = with_tables(
        "[render]\ndisk_radius_m = 0.01\nnoise_sigma = 2.0\n\n[tracker]\nborder_px = 3\n",
    )
    .unwrap();
    assert_eq!(s.render.disk_radius_m, 0.01);
    assert_eq!(s.render.noise_sigma, 2.0);
    assert_eq!(s.tracker.border_px, 3);
    let e = error_of("[render]\nblur_sigma_px = -1.0\n");
    assert!(e.contains("[render] blur_sigma_px"), "{e}");
    let e = error_of("[tracker]\nwindow = 3\n");
    assert!(
        e.contains("[tracker] window") && e.contains("unknown field"),
        "{e}"
    );
    let e = error_of("[render]\nocclusions = [{ point = 9, from = 0, to = 3 }]\n");
    assert!(
        e.contains("[render] occlusions") && e.contains("point 9"),
        "{e}"
    );
}

#[test]
fn boxes_are_read_and_checked() {
    let s = with_tables(
        "[[render.boxes]]\ncentre = [0.0, 0.0, 0.9]\nsize = [0.3, 0.2, 0.1]\nyaw_deg = 20\n\n[[render.boxes]]\ncentre = [0.1, 0.1, 1.0]\nsize = [0.1, 0.1, 0.1]\ntexel_mm = 2\n",
    )
    .unwrap();
    assert_eq!(s.render.boxes.len(), 2);
    assert_eq!(s.render.boxes[0].yaw_deg, 20.0);
    assert_eq!(s.render.boxes[0].texel_mm, 1.0);
    assert_eq!(s.render.boxes[1].texel_mm, 2.0);
    for (bad, needle) in [
        ("size = [0.3, 0.0, 0.1]", "size must be positive"),
        ("size = [0.3, 0.2, 0.1]\ntexel_mm = 0", "texel_mm"),
        ("size = [20.0, 20.0, 0.1]", "texels"),
    ] {
        let e = error_of(&format!(
            "[[render.boxes]]\ncentre = [0.0, 0.0, 0.9]\n{bad}\n"
        ));
        assert!(e.contains("[render] boxes") && e.contains(needle), "{e}");
    }
    let e = error_of(
        "[[render.boxes]]\ncentre = [0.0, 0.0, 0.9]\nsize = [0.1, 0.1, 0.1]\ncolour = 3\n",
    );
    assert!(e.contains("unknown field") && e.contains("colour"), "{e}");
}
