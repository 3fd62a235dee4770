//! The HTML reports open in a real browser (Debian's headless Chromium): the DOM has the table
//! and every figure as an image, and a screenshot shows the plotted curves (not a blank page
//! or broken images). Skips, saying so, when Chromium is absent, unless REQUIRE_BROWSER=1.

mod common;
use common::*;

use servo::Method;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Where Debian puts Chromium; `CHROMIUM` overrides.
fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    if path.is_file() {
        return Some(path);
    }
    assert!(
        std::env::var("REQUIRE_BROWSER").as_deref() != Ok("1"),
        "REQUIRE_BROWSER=1 but there is no Chromium at {} (apt-get install chromium)",
        path.display()
    );
    eprintln!(
        "skipped: no Chromium at {} (apt-get install chromium, or set CHROMIUM)",
        path.display()
    );
    None
}

/// Runs headless Chromium on `page` with `args` (a fresh profile, no network chatter); its
/// stdout. Killed after two minutes.
fn run_chromium(browser: &Path, work: &Path, page: &Path, args: &[&str]) -> String {
    let profile = work.join(format!("profile-{}", args.join("").len()));
    std::fs::create_dir_all(&profile).expect("profile dir");
    let url = format!(
        "file://{}",
        page.canonicalize().expect("page path").display()
    );
    let mut child = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .arg(&url)
        .stdout(Stdio::piped())
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .current_dir(work)
        .spawn()
        .expect("start chromium");
    let mut stdout = child.stdout.take().expect("stdout");
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut text).map(|_| text)
    });
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait for chromium") {
            assert!(status.success(), "chromium failed: {status}");
            break;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("chromium did not finish in two minutes");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    reader.join().expect("reader").expect("chromium's stdout")
}

/// Chromium and a fresh `dir` whose `out` holds what `trifocal-servo WORDS --out out` wrote
/// (it must succeed); None when there is no Chromium.
fn browser_and_report(name: &str, words: &str) -> Option<(PathBuf, PathBuf, PathBuf)> {
    let browser = chromium()?;
    let dir = temp_dir(name);
    let out = dir.join("out");
    trifocal_servo(words, &out);
    Some((browser, dir, out))
}

/// Runs `trifocal-servo WORDS --out out`, which must succeed.
fn trifocal_servo(words: &str, out: &Path) {
    let out = run_out(words, out);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The DOM has the summary table with a row per method and `images` embedded PNG figures.
fn assert_dom(dom: &str, methods: &[&str], images: usize) {
    assert!(
        dom.contains("<table id=\"summary\">"),
        "no table in the DOM"
    );
    for m in methods {
        assert!(dom.contains(&format!("<td>{m}</td>")), "no row for {m}");
    }
    assert_eq!(dom.matches("<img ").count(), images, "images in the DOM");
    assert_eq!(
        dom.matches("src=\"data:image/png;base64,").count(),
        images,
        "every image is an embedded PNG"
    );
}

#[test]
fn the_comparison_report_renders_in_a_browser() {
    let Some((browser, dir, out)) = browser_and_report("compare", "compare pure-translation")
    else {
        return;
    };
    let page = out.join("report.html");

    let dom = run_chromium(&browser, &dir, &page, &["--dump-dom"]);
    let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
    assert_dom(&dom, &names, 2 + 4 * names.len());

    let shot = dir.join("screenshot.png");
    run_chromium(
        &browser,
        &dir,
        &page,
        &[
            "--window-size=1400,3000",
            &format!("--screenshot={}", shot.display()),
        ],
    );
    let bytes = std::fs::read(&shot).expect("the screenshot");
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("screenshot header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("screenshot pixels");
    assert_eq!((info.width, info.height), (1400, 3000));
    let channels = info.color_type.samples();
    let pixels: Vec<&[u8]> = buf[..info.buffer_size()].chunks_exact(channels).collect();
    let ink = pixels.iter().filter(|p| p[..3] != [255, 255, 255]).count();
    assert!(
        ink > pixels.len() / 50,
        "the page looks blank: {ink} non-white pixels"
    );
    // The first method's camera path, in the first colour of the palette, is in the first
    // figure: the embedded images were decoded and drawn.
    let [r, g, b] = [31i32, 119, 180];
    let curve = pixels
        .iter()
        .filter(|p| {
            (i32::from(p[0]) - r).abs() + (i32::from(p[1]) - g).abs() + (i32::from(p[2]) - b).abs()
                < 24
        })
        .count();
    assert!(curve > 100, "no plotted curve on screen ({curve} pixels)");
}

#[test]
fn the_run_report_renders_in_a_browser() {
    let Some((browser, dir, out)) = browser_and_report("simulate", "simulate general-motion")
    else {
        return;
    };
    let dom = run_chromium(&browser, &dir, &out.join("report.html"), &["--dump-dom"]);
    assert_dom(&dom, &["trifocal"], 4);
}
