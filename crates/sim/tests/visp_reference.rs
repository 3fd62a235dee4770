//! Our baselines against ViSP 3.5 on the Table 1 cases, iteration by iteration.
//!
//! The reference is `visp_oracle` (../shared/tools/visp-reference, built from Debian's
//! libvisp-dev by its build.sh): vpServo EYEINHAND_CAMERA with the CURRENT interaction matrix and
//! the pseudo-inverse, driving a vpSimulatorCamera without velocity saturation. It is found via
//! the environment variable VISP_ORACLE or at a known path (vendor/visp-reference, where CI builds
//! it). Without it these tests print why and pass, so that the project never depends on ViSP,
//! unless REQUIRE_VISP=1 (as in CI), when a missing oracle fails them: a check that cannot run
//! is not a check that passed.

use servo::Method;
use sim::{PixelSigma, RunOptions, Scenario, Session};
use std::path::{Path, PathBuf};
use std::process::Command;

fn oracle() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("VISP_ORACLE") {
        let p = PathBuf::from(p);
        return p.is_file().then_some(p);
    }
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    [
        manifest.join("../../vendor/visp-reference/visp_oracle"),
        PathBuf::from("/tmp/visp-reference/visp_oracle"),
        manifest.join("../../../shared/tools/visp-reference/visp_oracle"),
        manifest.join("../../../../shared/tools/visp-reference/visp_oracle"),
    ]
    .into_iter()
    .find(|p| p.is_file())
}

/// The scenario in visp_oracle's `key values…` format (what its scen2txt.py writes).
fn oracle_text(s: &Scenario) -> String {
    let (t, tu) = s.initial_t_thetau_deg();
    let c = &s.camera;
    let mut out = format!(
        "name {}\nwidth {}\nheight {}\nfx {:?}\nfy {:?}\ncx {:?}\ncy {:?}\nt {:?} {:?} {:?}\nthetau_deg {:?} {:?} {:?}\ndt {:?}\nmax_iterations {}\n",
        s.name, c.width, c.height, c.fx, c.fy, c.cx, c.cy, t.x, t.y, t.z, tu.x, tu.y, tu.z,
        s.servo.dt, s.servo.max_iterations
    );
    for p in &s.points {
        out.push_str(&format!("point {:?} {:?} {:?}\n", p.x, p.y, p.z));
    }
    out
}

/// One row of the oracle's CSV: iteration, camera pose (t in m, θu in rad), twist.
struct OracleRow {
    t: [f64; 3],
    thetau: [f64; 3],
    twist: [f64; 6],
    rot_est_err_deg: f64,
}

fn run_oracle(exe: &Path, s: &Scenario, method: &str) -> Vec<OracleRow> {
    let dir = std::env::temp_dir().join(format!(
        "visp-reference-{}-{}-{}",
        std::process::id(),
        s.name,
        method
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let txt = dir.join("scenario.txt");
    std::fs::write(&txt, oracle_text(s)).unwrap();
    let csv = dir.join("out.csv");
    let out = Command::new(exe)
        .args([
            "run",
            txt.to_str().unwrap(),
            method,
            csv.to_str().unwrap(),
            "--lambda",
            "0.5",
        ])
        .output()
        .expect("run visp_oracle");
    assert!(
        out.status.success(),
        "visp_oracle failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            OracleRow {
                t: [v[2], v[3], v[4]],
                thetau: [v[5], v[6], v[7]],
                twist: [v[8], v[9], v[10], v[11], v[12], v[13]],
                rot_est_err_deg: v[17],
            }
        })
        .collect();
    std::fs::remove_dir_all(&dir).ok();
    rows
}

/// A built-in case as the oracle runs it: ViSP's loop does not stop when a point leaves the
/// image, so neither may ours.
fn scenario(case: &str) -> Scenario {
    let mut s = Scenario::builtin(case).unwrap();
    s.servo.stop_on_leave = false;
    s
}

fn run_ours(case: &str, method: Method) -> results::RunResult {
    let s = scenario(case);
    let opts = RunOptions::new(PixelSigma::ZERO, 1);
    let session = Session::new(&s, opts);
    let mut ctl = session.build_controller(method).unwrap();
    session.run(ctl.as_mut())
}

fn max_abs_diff(a: &nalgebra::Vector3<f64>, b: &[f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max)
}

/// Runs `method` (λ = 0.5, defaults otherwise) and returns the largest camera-position and
/// twist differences to the oracle over every iteration we ran, and how many we compared.
fn compare(exe: &Path, case: &str, method: Method, oracle_method: &str) -> (f64, f64, f64, usize) {
    let ours = run_ours(case, method);
    let theirs = run_oracle(exe, &scenario(case), oracle_method);
    assert!(ours.rows.len() > 100 && ours.rows.len() <= theirs.len());
    let (mut dt, mut dr, mut dv) = (0.0f64, 0.0f64, 0.0f64);
    for (a, b) in ours.rows.iter().zip(&theirs) {
        dt = dt.max(max_abs_diff(&a.translation, &b.t));
        dr = dr.max(max_abs_diff(&a.thetau_deg.map(f64::to_radians), &b.thetau));
        let v = a.twist.to_vector6();
        for k in 0..6 {
            dv = dv.max((v[k] - b.twist[k]).abs());
        }
    }
    (dt, dr, dv, ours.rows.len())
}

const CASES: [&str; 3] = ["pure-translation", "large-rotation", "general-motion"];

/// The oracle, or None after saying why the test is skipped.
fn oracle_or_skip() -> Option<PathBuf> {
    let exe = oracle();
    if exe.is_none() && std::env::var("REQUIRE_VISP").as_deref() == Ok("1") {
        panic!("REQUIRE_VISP=1 but visp_oracle is not built (vendor/visp-reference/build.sh, or set VISP_ORACLE)");
    }
    if exe.is_none() {
        eprintln!("SKIPPED: visp_oracle not found (set VISP_ORACLE or build ../shared/tools/visp-reference)");
    }
    exe
}

/// `method` follows the oracle's `oracle_method` on every case: camera positions within a
/// micrometre and rotations within a microradian at every iteration.
fn follows_visp(exe: &Path, method: Method, oracle_method: &str) {
    for case in CASES {
        let (dt, dr, dv, n) = compare(exe, case, method, oracle_method);
        eprintln!("{method} {case}: {n} iterations, max |Δt| = {dt:.2e} m, |Δθu| = {dr:.2e} rad, |Δξ| = {dv:.2e}");
        assert!(dt < 1e-6 && dr < 1e-6, "{case}: Δt {dt}, Δθu {dr}");
    }
}

#[test]
fn ibvs_follows_visp_to_a_micrometre() {
    if let Some(exe) = oracle_or_skip() {
        follows_visp(&exe, Method::Ibvs, "ibvs");
    }
}

/// PBVS with our pose estimate against ViSP's PBVS with vpPose (DEMENTHON then VIRTUAL_VS).
/// Both estimates are exact on noise-free points up to the solvers' stopping rules, so the
/// trajectories agree to well below a micrometre.
#[test]
fn pbvs_follows_visp() {
    if let Some(exe) = oracle_or_skip() {
        follows_visp(&exe, Method::Pbvs, "pbvs_pose");
    }
}

/// Our 2.5-D estimates ᶜR_d and Z/Z* exactly on noise-free non-planar points (virtual plane +
/// parallax), so it must follow ViSP's 2.5-D fed with the true rotation and depth ratio
/// (`25d_true`: same features, same reference point). ViSP's own non-planar homography (HLM)
/// is not a usable reference here: the oracle reports rotation estimate errors of tens of
/// degrees and more near convergence on these cases (`rot_est_err_deg`, printed below).
#[test]
fn two_half_d_follows_visp_with_exact_estimates() {
    let Some(exe) = oracle_or_skip() else {
        return;
    };
    follows_visp(&exe, Method::TwoHalfD, "25d_true");
    for case in CASES {
        // ViSP's own 2.5-D (HLM homography) agrees while its estimate is still exact.
        let (ours, hlm) = (
            run_ours(case, Method::TwoHalfD),
            run_oracle(&exe, &scenario(case), "25d"),
        );
        let exact = hlm.iter().take_while(|r| r.rot_est_err_deg < 1e-6).count();
        let dt = ours
            .rows
            .iter()
            .zip(&hlm)
            .take(exact)
            .map(|(a, b)| max_abs_diff(&a.translation, &b.t))
            .fold(0.0, f64::max);
        let worst = hlm.iter().map(|r| r.rot_est_err_deg).fold(0.0, f64::max);
        eprintln!("  ViSP HLM 2.5d on {case}: exact for {exact} iterations, max |Δt| there {dt:.2e} m; worst rotation estimate error later {worst:.1}°");
        assert!(
            exact > 100 && dt < 1e-6,
            "{case}: {exact} iterations, Δt {dt}"
        );
    }
}
