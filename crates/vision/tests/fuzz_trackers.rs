//! Fuzzing what `track` reads (issue 16): arbitrary bytes as an image file, and random small
//! images with random seeds for both trackers. Nothing panics, every error names its file,
//! and every tracked pixel is finite and inside the image. 256 cases each in CI
//! (`PROPTEST_CASES` raises the budget).

use nalgebra::Vector2;
use proptest::prelude::*;
use vision::{
    read_gray, BlobTracker, BlobTrackerParams, CornerParams, CornerTracker, GrayImage, TagDetector,
    TagDetectorParams, TagFamily,
};

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(256)
}

/// A `w` × `h` image of a few dark or bright disks on noise, from `seed`.
fn image(w: u32, h: u32, seed: u64) -> GrayImage {
    let mut state = seed | 1;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let disks: Vec<(f64, f64, f64, u8)> = (0..1 + next() % 4)
        .map(|_| {
            (
                (next() % u64::from(w)) as f64,
                (next() % u64::from(h)) as f64,
                1.0 + (next() % 12) as f64,
                (next() % 256) as u8,
            )
        })
        .collect();
    let background = (next() % 256) as u8;
    GrayImage::from_fn(w, h, |x, y| {
        let inside = disks
            .iter()
            .find(|(cx, cy, r, _)| (x as f64 - cx).hypot(y as f64 - cy) <= *r);
        let noise = (next() % 9) as i32 - 4;
        let v = inside.map_or(background, |d| d.3) as i32 + noise;
        image::Luma([v.clamp(0, 255) as u8])
    })
}

fn in_image(p: &Vector2<f64>, img: &GrayImage) -> bool {
    p.x.is_finite()
        && p.y.is_finite()
        && p.x >= -0.5
        && p.y >= -0.5
        && p.x <= f64::from(img.width()) - 0.5
        && p.y <= f64::from(img.height()) - 0.5
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn any_bytes_read_as_an_image_or_a_named_error(
        bytes in prop::collection::vec(any::<u8>(), 0..512),
        header in prop_oneof![
            Just(b"".to_vec()), Just(b"P5\n".to_vec()), Just(b"P5\n4 4\n255\n".to_vec()),
            Just(b"\x89PNG\r\n\x1a\n".to_vec()), Just(b"\xff\xd8\xff".to_vec()), Just(b"GIF89a".to_vec()),
        ],
    ) {
        let dir = std::env::temp_dir().join(format!("fuzz-images-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("frame.img");
        std::fs::write(&file, [header, bytes].concat()).unwrap();
        match read_gray(&file) {
            Ok(img) => prop_assert!(img.width() > 0 && img.height() > 0),
            Err(e) => {
                let message = e.to_string();
                prop_assert!(message.contains("frame.img") && !message.contains('\n'), "{}", message);
            }
        }
    }

    #[test]
    fn trackers_never_panic_and_keep_pixels_in_the_image(
        w in 1u32..48, h in 1u32..48, seed in any::<u64>(),
        seeds in prop::collection::vec((-10.0..60.0f64, -10.0..60.0f64), 1..5),
        frames in 1usize..4,
    ) {
        let first = image(w, h, seed);
        let seeds: Vec<Vector2<f64>> = seeds.iter().map(|&(u, v)| Vector2::new(u, v)).collect();
        let mut out = vec![None; seeds.len()];
        if let Ok((mut blobs, _)) = BlobTracker::new_keep_going(&first, &seeds, BlobTrackerParams::default()) {
            for k in 0..frames {
                let img = image(w, h, seed.wrapping_add(k as u64 + 1));
                blobs.track(&img, &mut out);
                for p in out.iter().flatten() {
                    prop_assert!(in_image(p, &img), "blob at {:?} in {}×{}", p, w, h);
                }
            }
        }
        // the AprilTag detector on every image size from 1 × 1 (a 1 × 1 image crashed the
        // library before the size guard), each family in turn
        let family = TagFamily::ALL[(seed % 8) as usize];
        let mut tags = TagDetector::new(TagDetectorParams { family, ..Default::default() }).unwrap();
        for d in tags.detect(&first) {
            prop_assert!(d.corners.iter().all(|p| in_image(p, &first)), "tag at {:?} in {}×{}", d.corners, w, h);
        }
        let mut corners = CornerTracker::with_points(&first, &seeds, CornerParams::default());
        let mut detected = CornerTracker::detect(&first, CornerParams::default());
        for k in 0..frames {
            let img = image(w, h, seed.wrapping_add(k as u64 + 7));
            for tracker in [&mut corners, &mut detected] {
                let mut out = vec![None; tracker.len()];
                tracker.track(&img, &mut out);
                for p in out.iter().flatten() {
                    prop_assert!(in_image(p, &img), "corner at {:?} in {}×{}", p, w, h);
                }
            }
        }
    }
}
