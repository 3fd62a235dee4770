//! The comparison methods' scenario tables (`[ibvs]`, `[pbvs]`, `[all-tensor]`, `[tensor-pbvs]`,
//! `["2.5d"]`, `[homography]`): parsed into `Scenario.methods`, defaults when absent, and
//! one-line errors that name the table and the field.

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
            "test.toml: [ibvs] lambda: must be positive and finite (got 0)",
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
