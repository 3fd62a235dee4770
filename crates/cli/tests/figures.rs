//! The figures and reports of real runs: every file exists, the PNGs decode to the figure's
//! size with real content (many colours, ink in every quarter), the SVGs carry their titles,
//! axis labels and legends as text, and the HTML embeds every figure.

use report::{Figure, MethodOutcome};
use results::{NoiseLabel, RunResult};
use servo::Method;
use sim::{RunOptions, Scenario, Session};

const NOISELESS: NoiseLabel = NoiseLabel {
    sigma_px: 0.0,
    seed: 1,
};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("report-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

fn run(scenario: &Scenario, method: Method) -> RunResult {
    let opts = RunOptions::from_scenario(scenario);
    let session = Session::new(scenario, opts);
    let mut controller = session.build_controller(method).expect("controller");
    session.run(controller.as_mut())
}

/// Decodes a PNG: (width, height, RGB bytes).
fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("buffer size")];
    let info = reader.next_frame(&mut buf).expect("PNG frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The PNG has the figure's size, many distinct colours, and non-white pixels in each quarter
/// of the image (a plot, not a blank or a corner of one).
fn assert_png_has_content(figure: &Figure, bytes: &[u8]) {
    let (w, h, rgb) = decode_png(bytes);
    assert_eq!((w, h), (figure.width, figure.height), "{}", figure.stem);
    let pixels: Vec<[u8; 3]> = rgb.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let colours: HashSet<[u8; 3]> = pixels.iter().copied().collect();
    assert!(
        colours.len() > 50,
        "{}: {} colours",
        figure.stem,
        colours.len()
    );
    for (qx, qy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
        let ink = (0..h / 2)
            .flat_map(|y| (0..w / 2).map(move |x| (x + qx * w / 2, y + qy * h / 2)))
            .filter(|&(x, y)| pixels[(y * w + x) as usize] != [255, 255, 255])
            .count();
        let share = ink as f64 / f64::from(w * h / 4);
        assert!(
            share > 0.01,
            "{}: quarter ({qx}, {qy}) is blank",
            figure.stem
        );
    }
}

fn assert_svg_says(svg: &str, stem: &str, texts: &[&str]) {
    assert!(
        svg.starts_with("<svg") || svg.starts_with("<?xml"),
        "{stem}"
    );
    assert!(svg.trim_end().ends_with("</svg>"), "{stem}");
    for text in texts {
        assert!(svg.contains(text), "{stem}.svg lacks {text:?}");
    }
}

#[test]
fn a_run_has_four_figures_with_axes_units_and_legends() {
    let scenario = Scenario::builtin("general-motion").expect("built-in");
    let result = run(&scenario, Method::Trifocal);
    let dir = temp_dir("single");
    let start = std::time::Instant::now();
    let html_path = report::write_run_report(&dir, &scenario.setup(), &result).expect("report");
    eprintln!("figures and report of one run in {:?}", start.elapsed());

    let expected: [(&str, &[&str]); 4] = [
        (
            "camera_path",
            &["Camera path", "x (m)", "y (m)", "z (m)", "start", "goal"],
        ),
        (
            "image_trajectories",
            &[
                "Image trajectories",
                "u (px)",
                "v (px)",
                "initial image",
                "desired image",
            ],
        ),
        (
            "control_inputs",
            &[
                "Control inputs",
                "time (s)",
                "(m/s)",
                "(rad/s)",
                "vx",
                "vz",
                "ωx",
                "ωz",
            ],
        ),
        ("errors", &["Task errors", "time (s)", "‖e‖", "e₁"]),
    ];
    let figures = report::run_figures(&scenario.setup(), &result).expect("figures");
    assert_eq!(figures.len(), expected.len());
    let html = std::fs::read_to_string(&html_path).expect("read report.html");
    for (figure, (stem, texts)) in figures.iter().zip(expected) {
        assert_eq!(figure.stem, stem);
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).expect("svg file");
        assert_eq!(svg, figure.svg, "the file is the figure");
        assert_svg_says(&svg, stem, texts);
        let png = std::fs::read(dir.join(format!("{stem}.png"))).expect("png file");
        assert_png_has_content(figure, &png);
        assert!(
            html.contains(&format!("href=\"{stem}.svg\"")),
            "{stem} not linked"
        );
    }
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), 4);
    assert!(html.contains("<table id=\"summary\">") && html.contains("<td>trifocal</td>"));
}

#[test]
fn a_comparison_has_combined_and_per_method_figures() {
    let scenario = Scenario::builtin("pure-translation").expect("built-in");
    let results: Vec<RunResult> = Method::ALL.iter().map(|&m| run(&scenario, m)).collect();
    let mut outcomes: Vec<MethodOutcome> = results
        .iter()
        .map(|r| MethodOutcome::Ran(Box::new(report::ComparisonEntry::from_result(r))))
        .collect();
    outcomes.push(MethodOutcome::SetupFailed(report::SetupFailure {
        scenario: scenario.name.clone(),
        method: "broken".into(),
        setup_error: "a <reason>".into(),
    }));
    let mut refs: Vec<Option<&RunResult>> = results.iter().map(Some).collect();
    refs.push(None);
    let dir = temp_dir("comparison");
    let html_path =
        report::write_comparison_report(&dir, &scenario.setup(), &outcomes, &refs, NOISELESS)
            .expect("report");
    for stem in ["camera_paths", "pose_errors"] {
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).expect("svg");
        let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        assert_svg_says(&svg, stem, &names);
        assert!(dir.join(format!("{stem}.png")).is_file());
    }
    for m in Method::ALL {
        for stem in [
            "camera_path",
            "image_trajectories",
            "control_inputs",
            "errors",
        ] {
            assert!(dir.join(m.name()).join(format!("{stem}.png")).is_file());
            assert!(dir.join(m.name()).join(format!("{stem}.svg")).is_file());
        }
    }
    assert!(!dir.join("broken").exists());
    let html = std::fs::read_to_string(html_path).expect("html");
    let images = html.matches("src=\"data:image/png;base64,").count();
    assert_eq!(images, 2 + 4 * Method::ALL.len());
    assert!(html.contains("cannot set up: a &lt;reason&gt;"));
}

#[test]
fn runs_without_errors_or_visible_points_still_draw() {
    let scenario = Scenario::builtin("general-motion").expect("built-in");
    let mut result = run(&scenario, Method::Trifocal);
    // As if every step had failed and half the points were behind the camera at times.
    for (k, row) in result.rows.iter_mut().enumerate() {
        row.error.clear();
        row.error_norm = None;
        if k % 3 == 0 {
            for p in row.pixels.iter_mut().step_by(2) {
                *p = None;
            }
        }
    }
    let figures = report::run_figures(&scenario.setup(), &result).expect("figures");
    assert_eq!(figures.len(), 4);
    for f in &figures {
        assert!(f.png.starts_with(b"\x89PNG"), "{}", f.stem);
    }
}

#[test]
fn a_comparison_where_no_method_could_be_set_up_still_reports() {
    let scenario = Scenario::builtin("general-motion").expect("built-in");
    let outcomes = vec![MethodOutcome::SetupFailed(report::SetupFailure {
        scenario: scenario.name.clone(),
        method: "trifocal".into(),
        setup_error: "no".into(),
    })];
    let dir = temp_dir("all-failed");
    let html =
        report::write_comparison_report(&dir, &scenario.setup(), &outcomes, &[None], NOISELESS)
            .expect("report");
    let html = std::fs::read_to_string(html).expect("html");
    assert_eq!(html.matches("data:image/png;base64,").count(), 2);
    assert!(html.contains("cannot set up: no"));
}

/// A run that blew up (issue 16, row 5: `k1 = 1e308` drew its figures for ever): rows with
/// 1e300-sized translations, twists, errors and pixels still give every figure, in seconds,
/// because the axes are clamped.
#[test]
fn figures_of_a_run_with_huge_values_are_drawn_quickly() {
    let scenario = Scenario::default_builtin().unwrap();
    let mut result = run(&scenario, Method::Ibvs);
    for (k, row) in result.rows.iter_mut().enumerate() {
        let huge = 10f64.powi((k as i32 * 7).min(300));
        row.translation *= huge;
        row.twist.v *= huge;
        row.twist.w *= huge;
        row.error.iter_mut().for_each(|e| *e *= huge);
        row.error_norm = row.error_norm.map(|e| e * huge);
        for p in row.pixels.iter_mut().flatten() {
            *p *= huge;
        }
    }
    let start = std::time::Instant::now();
    let figures = report::run_figures(&scenario.setup(), &result).expect("figures");
    assert_eq!(figures.len(), 4);
    // Not a timing assert on speed: a hang (the bug) takes minutes; any drawing takes < 1 s.
    assert!(start.elapsed().as_secs() < 60, "{:?}", start.elapsed());
}
