use super::*;
use approx::assert_relative_eq;
use geometry::Camera;
use rand::{Rng, SeedableRng};

fn camera() -> Camera {
    Camera::new(700.0, 700.0, 320.0, 240.0, 640, 480)
}

/// The darkness-weighted centroid and total darkness (grey levels · pixels) of a whole image.
fn image_moments(image: &GrayImage, background: f64) -> (Vector2<f64>, f64) {
    let (mut m0, mut mx, mut my) = (0.0, 0.0, 0.0);
    for (x, y, p) in image.enumerate_pixels() {
        let w = background - p.0[0] as f64;
        m0 += w;
        mx += w * x as f64;
        my += w * y as f64;
    }
    (Vector2::new(mx / m0, my / m0), m0)
}

/// A random camera pose looking at the disk centre from 0.5–1.2 m, tilted up to 45°.
fn random_view(rng: &mut ChaCha8Rng, centre: &Vec3) -> Pose {
    let tilt = Vec3::new(
        rng.random_range(-0.8..0.8),
        rng.random_range(-0.8..0.8),
        rng.random_range(-3.0..3.0),
    );
    let rotation = nalgebra::Rotation3::new(tilt * 0.5);
    let depth = rng.random_range(0.5..1.2);
    // camera centre on the ray −depth along the camera's optical axis from the disk centre,
    // shifted so the disk is not exactly on the axis
    let offset = Vec3::new(
        rng.random_range(-0.1..0.1),
        rng.random_range(-0.1..0.1),
        0.0,
    );
    let axis = rotation * Vec3::z();
    let centre_cam = centre - axis * depth + rotation * offset;
    Pose::new(rotation, centre_cam)
}

#[test]
fn fronto_parallel_disk_is_a_circle_centred_on_the_projection() {
    let cam = camera();
    let disk = Disk::facing_desired(Vec3::new(0.05, -0.03, 0.8), 0.01);
    let pose = Pose::new(Default::default(), Vec3::new(0.02, 0.01, -0.1));
    let c = disk_ellipse_centre(&cam, &pose.inverse(), &disk).unwrap();
    let p = cam.to_pixel(&pose.inverse().transform(&disk.centre));
    assert!((c - p).norm() < 1e-9, "{c} vs {p}");
}

#[test]
fn tilted_disk_ellipse_centre_is_off_the_projection() {
    let cam = camera();
    let disk = Disk::facing_desired(Vec3::new(0.0, 0.0, 0.8), 0.02);
    let pose = Pose::from_thetau(Vec3::new(0.3, 0.0, 0.1), Vec3::new(0.0, -0.5, 0.0));
    let c = disk_ellipse_centre(&cam, &pose.inverse(), &disk).unwrap();
    let p = cam.to_pixel(&pose.inverse().transform(&disk.centre));
    assert!((c - p).norm() > 0.05, "{c} vs {p}");
}

#[test]
fn rendered_centroid_and_area_match_the_projected_ellipse() {
    let cam = camera();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let settings = RenderSettings::default();
    let contrast = settings.background - settings.foreground;
    for _ in 0..30 {
        let radius = rng.random_range(0.005..0.02);
        let disk = Disk::facing_desired(
            Vec3::new(
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.1..0.1),
                0.9,
            ),
            radius,
        );
        let pose = random_view(&mut rng, &disk.centre);
        let mut renderer = DiskRenderer::new(cam, vec![disk], settings.clone());
        let mut image = renderer.blank_image();
        renderer.render(&pose, 0, &mut image);
        let (centroid, mass) = image_moments(&image, settings.background);
        let centre = disk_ellipse_centre(&cam, &pose.inverse(), &disk).unwrap();
        // the area of the image of the disk: |det H⁻¹|-scaled disk area, integrated exactly by
        // sampling the ellipse's own conic on a fine grid is costly; compare with the centroid
        // of 16× supersampled coverage instead, and the area with π a b of the conic.
        let h = disk.plane_to_image(&cam, &pose.inverse());
        let conic = h.try_inverse().unwrap().transpose()
            * Mat3::from_diagonal(&Vec3::new(1.0, 1.0, -radius * radius))
            * h.try_inverse().unwrap();
        let a2 = conic.fixed_view::<2, 2>(0, 0).into_owned();
        let centre_h = Vec3::new(centre.x, centre.y, 1.0);
        let k = -(centre_h.transpose() * conic * centre_h)[0];
        let area = std::f64::consts::PI * k / a2.determinant().sqrt();
        assert!(
            (centroid - centre).norm() < 0.02,
            "centroid {centroid} vs ellipse centre {centre} (radius {radius})"
        );
        assert_relative_eq!(mass / contrast, area, max_relative = 0.01);
    }
}

#[test]
fn noise_is_seeded_and_blur_keeps_the_centroid() {
    let cam = camera();
    let disk = Disk::facing_desired(Vec3::new(0.02, 0.01, 0.9), 0.01);
    let pose = Pose::from_thetau(Vec3::new(0.05, 0.0, 0.0), Vec3::new(0.1, 0.2, 0.0));
    let noisy = RenderSettings {
        noise_sigma: 3.0,
        seed: 5,
        ..Default::default()
    };
    let render = |s: RenderSettings| {
        let mut r = DiskRenderer::new(cam, vec![disk], s);
        let mut im = r.blank_image();
        r.render(&pose, 0, &mut im);
        im
    };
    assert_eq!(render(noisy.clone()), render(noisy.clone()));
    assert_ne!(
        render(noisy.clone()),
        render(RenderSettings { seed: 6, ..noisy })
    );
    let sharp = render(RenderSettings::default());
    let blurred = render(RenderSettings {
        blur_sigma_px: 1.5,
        ..Default::default()
    });
    assert_ne!(sharp, blurred);
    let bg = RenderSettings::default().background;
    let (c0, m0) = image_moments(&sharp, bg);
    let (c1, m1) = image_moments(&blurred, bg);
    assert!((c0 - c1).norm() < 0.02, "{c0} vs {c1}");
    assert_relative_eq!(m0, m1, max_relative = 0.01);
}

#[test]
fn occluded_and_behind_disks_are_not_drawn() {
    let cam = camera();
    let disks = vec![
        Disk::facing_desired(Vec3::new(0.0, 0.0, 0.9), 0.01),
        Disk::facing_desired(Vec3::new(0.1, 0.0, -0.5), 0.01),
    ];
    let settings = RenderSettings {
        occlusions: vec![Occlusion {
            point: 0,
            from: 3,
            to: 5,
        }],
        ..Default::default()
    };
    let mut r = DiskRenderer::new(cam, disks, settings);
    let mut im = r.blank_image();
    r.render(&Pose::identity(), 3, &mut im);
    assert!(im.iter().all(|&p| p == 235));
    r.render(&Pose::identity(), 5, &mut im);
    assert!(im.iter().any(|&p| p < 100));
}

#[test]
fn brightness_change_maps_grey_levels() {
    let cam = camera();
    let s = RenderSettings {
        gain: 0.5,
        offset: 40.0,
        ..Default::default()
    };
    let mut r = DiskRenderer::target(cam, &[Vec3::new(0.0, 0.0, 1.0)], s);
    let mut im = r.blank_image();
    r.render(&Pose::identity(), 0, &mut im);
    assert_eq!(
        im.get_pixel(0, 0).0[0],
        (0.5f64 * 235.0 + 40.0).round() as u8
    );
    assert_eq!(
        im.get_pixel(320, 240).0[0],
        (0.5f64 * 20.0 + 40.0).round() as u8
    );
}

#[test]
fn settings_validation_names_the_field() {
    let bad = RenderSettings {
        disk_radius_m: -1.0,
        ..Default::default()
    };
    assert_eq!(bad.validate().unwrap_err().field, "disk_radius_m");
    let bad = RenderSettings {
        foreground: 240.0,
        ..Default::default()
    };
    assert_eq!(bad.validate().unwrap_err().field, "foreground");
    let bad = RenderSettings {
        noise_sigma: f64::NAN,
        ..Default::default()
    };
    assert_eq!(bad.validate().unwrap_err().field, "noise_sigma");
    assert!(RenderSettings::default().validate().is_ok());
}

#[test]
fn the_sensor_blurs_changes_brightness_and_adds_seeded_noise() {
    let mut sharp = GrayImage::from_pixel(64, 48, image::Luma([100]));
    sharp.put_pixel(30, 20, image::Luma([200]));
    let settings = RenderSettings {
        blur_sigma_px: 1.0,
        gain: 0.5,
        offset: 10.0,
        ..Default::default()
    };
    let mut out = GrayImage::new(1, 1);
    Sensor::new(&settings).expose(&sharp, &mut out);
    assert_eq!(out.dimensions(), (64, 48));
    // uniform parts: 0.5·100 + 10; the bright pixel is spread over its neighbours
    assert_eq!(out.get_pixel(5, 5).0[0], 60);
    let peak = out.get_pixel(30, 20).0[0];
    assert!(peak > 60 && peak < 110, "{peak}");
    assert!(out.get_pixel(31, 20).0[0] > 60);
    // noise: seeded, of the given spread
    let noisy = RenderSettings {
        noise_sigma: 4.0,
        seed: 7,
        ..Default::default()
    };
    let (mut a, mut b) = (GrayImage::new(64, 48), GrayImage::new(64, 48));
    Sensor::new(&noisy).expose(&sharp, &mut a);
    Sensor::new(&noisy).expose(&sharp, &mut b);
    assert_eq!(a, b);
    let d: Vec<f64> = a
        .iter()
        .zip(sharp.iter())
        .map(|(x, y)| *x as f64 - *y as f64)
        .collect();
    let sd = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    assert!((sd - 4.0).abs() < 0.3, "noise sd {sd}");
}
