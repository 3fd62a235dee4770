//! `track` pointed at real footage as a user would: ViSP's mire-2 PGM sequence (Debian's
//! visp-images-data) by its printf pattern and range, the five white dots seeded at vpDot2's
//! first-frame centroids, statuses in the CSV, annotated frames, and the one-line errors for
//! bad seeds, patterns, files and formats. FAILS when the data is missing (install it with
//! `apt-get install -y visp-images-data`); never skips.

mod common;
use common::*;

use std::path::{Path, PathBuf};

fn mire2() -> String {
    let dir = visp_images("mire-2", "image.0001.pgm");
    dir.join("image.%04d.pgm").to_str().unwrap().to_string()
}

/// vpDot2's track of mire-2 (the vision crate's fixture, made by visp_track).
fn vpdot2() -> Vec<Vec<Option<(f64, f64)>>> {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../vision/tests/fixtures/mire-2.dot2.csv"),
    )
    .unwrap();
    let mut rows: Vec<Vec<Option<(f64, f64)>>> = Vec::new();
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let (k, id): (usize, usize) = (c[0].parse().unwrap(), c[1].parse().unwrap());
        if rows.len() <= k {
            rows.resize(k + 1, vec![None; 5]);
        }
        rows[k][id] = c[2].parse().ok().zip(c[3].parse().ok());
    }
    rows
}

fn seeds_file(dir: &Path, extra: &str) -> PathBuf {
    let text: String = vpdot2()[0]
        .iter()
        .map(|p| {
            let (u, v) = p.unwrap();
            format!("{u},{v}\n")
        })
        .collect();
    let file = dir.join("seeds.csv");
    std::fs::write(&file, format!("{text}{extra}")).unwrap();
    file
}

#[test]
fn mire2_by_pattern_holds_every_dot_with_statuses_and_annotated_frames() {
    let dir = temp_dir("mire2");
    let seeds = seeds_file(&dir, "");
    let out = dir.join("dots.csv");
    let r = run(&[
        "track",
        &mire2(),
        "--first",
        "1",
        "--last",
        "501",
        "--points",
        path(&seeds),
        "--save-frames",
        "100",
        "--out",
        path(&out),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "frame,file,u0,v0,status0,u1,v1,status1,u2,v2,status2,u3,v3,status3,u4,v4,status4"
    );
    let reference = vpdot2();
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for (k, line) in lines.enumerate() {
        let c: Vec<&str> = line.split(',').collect();
        assert_eq!(c[0], k.to_string());
        assert!(c[1].ends_with(&format!("image.{:04}.pgm", k + 1)), "{line}");
        for id in 0..5 {
            assert_eq!(c[4 + 3 * id], "tracked", "{line}");
            let (u, v): (f64, f64) = (
                c[2 + 3 * id].parse().unwrap(),
                c[3 + 3 * id].parse().unwrap(),
            );
            let (ru, rv) = reference[k][id].unwrap();
            worst = worst.max(((u - ru).powi(2) + (v - rv).powi(2)).sqrt());
        }
        n += 1;
    }
    assert_eq!(n, 501);
    assert!(worst < 1.0, "farthest from vpDot2: {worst} px");
    for k in [0, 100, 200, 300, 400, 500] {
        let png = dir.join(format!("annotated_{k:05}.png"));
        let im = image::open(&png).unwrap().into_rgb8();
        assert_eq!(im.dimensions(), (384, 288));
        // a green cross at dot 0's centre
        let (u, v) = reference[k][0].unwrap();
        let p = im.get_pixel(u.round() as u32, v.round() as u32).0;
        assert!(p[1] > 150 && p[0] < 50, "frame {k}: {p:?}");
    }
    assert!(dir.join("track.gif").metadata().unwrap().len() > 1000);
}

#[test]
fn a_bad_seed_is_one_line_and_keep_going_runs_the_others() {
    let dir = temp_dir("bad-seed");
    // a sixth seed on the black square between the dots: no blob there
    let seeds = seeds_file(&dir, "130,190\n");
    let args = |extra: &[&str]| {
        let mut a = vec!["track".to_string(), mire2(), "--last".into(), "40".into()];
        a.extend(["--points".to_string(), path(&seeds).to_string()]);
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let r = run(&args(&[]).iter().map(String::as_str).collect::<Vec<_>>());
    assert_bad_input(
        &r,
        &[
            "image.0001.pgm",
            "seed 5 at pixel (130.0, 190.0)",
            "in the window x ",
        ],
    );
    let r = run(&args(&["--keep-going"])
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>());
    assert!(r.status.success(), "{}", stderr(&r));
    let err = stderr(&r);
    assert!(
        err.starts_with("warning: ") && err.contains("seed 5"),
        "{err}"
    );
    let text = String::from_utf8_lossy(&r.stdout);
    assert_eq!(text.lines().count(), 41);
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        assert!((0..5).all(|id| c[4 + 3 * id] == "tracked"), "{line}");
        assert_eq!(&c[17..20], ["", "", "lost"], "{line}");
    }
}

#[test]
fn bad_patterns_files_and_formats_are_one_line_errors() {
    let dir = temp_dir("bad-inputs");
    let seeds = seeds_file(&dir, "");
    let pts = path(&seeds);
    let pattern = mire2();
    let bad_pattern = pattern.replace("%04d", "%s");
    assert_bad_input(
        &run(&["track", &bad_pattern, "--points", pts]),
        &["bad image pattern", "%s"],
    );
    // an explicit range past the end: the first missing file is named
    assert_bad_input(
        &run(&[
            "track", &pattern, "--first", "500", "--last", "502", "--points", pts,
        ]),
        &["image.0502.pgm", "no such image file"],
    );
    assert_bad_input(
        &run(&["track", path(&dir.join("none.pgm")), "--points", pts]),
        &["none.pgm", "no such image file"],
    );
    assert_bad_input(
        &run(&["track", path(&dir.join("nothing*.pgm")), "--points", pts]),
        &["nothing*.pgm", "no image matches"],
    );
    let text = dir.join("notes.pgm");
    std::fs::write(&text, "not an image\n").unwrap();
    assert_bad_input(
        &run(&["track", path(&text), "--points", pts]),
        &["notes.pgm", "unsupported image format"],
    );
    let bmp = dir.join("frame.bmp");
    std::fs::write(&bmp, b"BM\x3a\x00\x00\x00\x00\x00\x00\x00\x36\x00\x00\x00").unwrap();
    assert_bad_input(
        &run(&["track", path(&bmp), "--points", pts]),
        &["frame.bmp", "unsupported image format"],
    );
    let truncated = dir.join("cut.pgm");
    std::fs::write(&truncated, b"P5\n384 288\n255\n\x10\x20").unwrap();
    assert_bad_input(
        &run(&["track", path(&truncated), "--points", pts]),
        &["cut.pgm", "cannot decode"],
    );
    assert_bad_input(
        &run(&["track", path(&text), "--first", "3", "--points", pts]),
        &["--first/--last"],
    );
    assert_bad_input(
        &run(&[
            "track",
            &pattern,
            "--last",
            "3",
            "--points",
            pts,
            "--save-frames",
            "1",
        ]),
        &["--save-frames", "--frames-dir"],
    );
}

/// A list of 16-bit colour PNGs (mire-2's first frames converted) tracks like the PGMs, and
/// a quoted glob lists them in natural order.
#[test]
fn sixteen_bit_colour_frames_and_globs_track_like_the_pgms() {
    let dir = temp_dir("png16");
    let pattern = mire2();
    for k in 1..=12u32 {
        let grey = image::open(pattern.replace("%04d", &format!("{k:04}")))
            .unwrap()
            .into_luma8();
        let rgb = image::ImageBuffer::<image::Rgb<u16>, _>::from_fn(
            grey.width(),
            grey.height(),
            |x, y| {
                let v = grey.get_pixel(x, y).0[0] as u16 * 257;
                image::Rgb([v, v, v])
            },
        );
        rgb.save(dir.join(format!("f{k}.png"))).unwrap();
    }
    let seeds = seeds_file(&dir, "");
    let r = run(&["track", path(&dir.join("f*.png")), "--points", path(&seeds)]);
    assert!(r.status.success(), "{}", stderr(&r));
    let glob_csv = String::from_utf8_lossy(&r.stdout).to_string();
    let r = run(&["track", &pattern, "--last", "12", "--points", path(&seeds)]);
    assert!(r.status.success(), "{}", stderr(&r));
    let pgm_csv = String::from_utf8_lossy(&r.stdout).to_string();
    let cells = |t: &str| -> Vec<Vec<String>> {
        t.lines()
            .skip(1)
            .map(|l| l.split(',').skip(2).map(str::to_string).collect())
            .collect()
    };
    let (a, b) = (cells(&glob_csv), cells(&pgm_csv));
    assert_eq!(a.len(), 12);
    assert_eq!(a, b, "natural order f1, f2, …, f12 and identical tracks");
    assert!(glob_csv.lines().nth(12).unwrap().contains("f12.png"));
}

/// `track --tracker apriltag` on ViSP's AprilTag photograph and a benchmark image: one CSV row
/// per image and tag, `frame,file,id,u0,v0,…,u3,v3`, the ids ViSP's detector finds.
#[test]
fn apriltags_are_detected_into_one_row_per_tag() {
    let dir = Path::new("/usr/share/visp-images-data/ViSP-images/AprilTag");
    let photo = dir.join("AprilTag.pgm");
    let bench = dir.join("benchmark/640x480/tag36_11_640x480.png");
    let out = run(&["track", path(&photo), path(&bench), "--tracker", "apriltag"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = String::from_utf8(out.stdout).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("frame,file,id,u0,v0,u1,v1,u2,v2,u3,v3"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let ids = |frame: &str| -> Vec<u32> {
        rows.iter()
            .filter(|r| r[0] == frame)
            .map(|r| r[2].parse().unwrap())
            .collect()
    };
    assert_eq!(ids("0"), (8..20).collect::<Vec<_>>());
    assert_eq!(ids("1"), (0..5).collect::<Vec<_>>());
    assert!(rows
        .iter()
        .all(|r| r.len() == 11 && r[3..].iter().all(|x| x.parse::<f64>().is_ok())));
    let bad = run(&[
        "track",
        path(&photo),
        "--tracker",
        "apriltag",
        "--tag-family",
        "tag99h1",
    ]);
    assert_bad_input(
        &bad,
        &["--tag-family tag99h1: unknown family (known: tag36h11"],
    );
}
