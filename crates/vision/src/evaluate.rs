//! Comparing a track with a reference track of the same points on the same frames (ViSP's
//! `vpDot2` on real footage, as written by `visp_track`): how many points end on target, how
//! many measurements sit on a wrong blob, how far the centres are from the reference's.

use nalgebra::Vector2;
use std::path::Path;

/// Per frame, per point: the measured pixel, or None while lost.
pub type PointTrack = Vec<Vec<Option<Vector2<f64>>>>;

/// The figures of [`compare_tracks`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackComparison {
    /// Points measured in the last frame within `wrong_px` of the reference there.
    pub on_target_last: usize,
    /// Points.
    pub points: usize,
    /// Frames.
    pub frames: usize,
    /// Frames in which some point was measured more than `wrong_px` from the reference (or
    /// where the reference has lost it): a measurement on a wrong blob.
    pub wrong_frames: usize,
    /// (frame, point) measurements more than `wrong_px` from the reference.
    pub wrong_measurements: usize,
    /// (frame, point) pairs the reference measured and we did not.
    pub missed: usize,
    /// Median and 95th percentile of the distance to the reference over the measurements of
    /// both within `wrong_px` (pixels); None without any.
    pub median_px: Option<f64>,
    /// See `median_px`.
    pub p95_px: Option<f64>,
}

/// Compares `ours` with `reference` (same frames and points); a measurement farther than
/// `wrong_px` from the reference's, or one where the reference has none, is on a wrong blob.
pub fn compare_tracks(ours: &PointTrack, reference: &PointTrack, wrong_px: f64) -> TrackComparison {
    let frames = ours.len().min(reference.len());
    let points = ours.first().map_or(0, Vec::len);
    let mut distances = Vec::new();
    let (mut wrong_frames, mut wrong, mut missed, mut on_target_last) = (0, 0, 0, 0);
    for k in 0..frames {
        let mut bad = false;
        for id in 0..points {
            let (a, b) = (
                ours[k].get(id).copied().flatten(),
                reference[k].get(id).copied().flatten(),
            );
            match (a, b) {
                (Some(a), Some(b)) => {
                    let d = (a - b).norm();
                    if d > wrong_px {
                        bad = true;
                        wrong += 1;
                    } else {
                        distances.push(d);
                        if k + 1 == frames {
                            on_target_last += 1;
                        }
                    }
                }
                (Some(_), None) => {
                    bad = true;
                    wrong += 1;
                }
                (None, Some(_)) => missed += 1,
                (None, None) => {}
            }
        }
        if bad {
            wrong_frames += 1;
        }
    }
    distances.sort_by(f64::total_cmp);
    let quantile = |q: f64| {
        (!distances.is_empty())
            .then(|| distances[((q * (distances.len() - 1) as f64).round()) as usize])
    };
    TrackComparison {
        on_target_last,
        points,
        frames,
        wrong_frames,
        wrong_measurements: wrong,
        missed,
        median_px: quantile(0.5),
        p95_px: quantile(0.95),
    }
}

/// Reads a point track in `visp_track`'s CSV (`frame,dot,u,v`, a header line, frames from 0,
/// u and v empty while lost).
pub fn read_point_track(path: &Path) -> Result<PointTrack, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read ({e})", path.display()))?;
    parse_point_track(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Parses `visp_track`'s CSV (see [`read_point_track`]).
pub fn parse_point_track(text: &str) -> Result<PointTrack, String> {
    let mut track: PointTrack = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || (i == 0 && line.starts_with("frame")) {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        let bad = || format!("line {}: expected `frame,dot,u,v` (got `{line}`)", i + 1);
        if cells.len() != 4 {
            return Err(bad());
        }
        let frame: usize = cells[0].parse().map_err(|_| bad())?;
        let dot: usize = cells[1].parse().map_err(|_| bad())?;
        let point = match (cells[2], cells[3]) {
            ("", "") => None,
            (u, v) => Some(Vector2::new(
                u.parse().map_err(|_| bad())?,
                v.parse().map_err(|_| bad())?,
            )),
        };
        if track.len() <= frame {
            track.resize(frame + 1, Vec::new());
        }
        let row = &mut track[frame];
        if row.len() <= dot {
            row.resize(dot + 1, None);
        }
        row[dot] = point;
    }
    let points = track.iter().map(Vec::len).max().unwrap_or(0);
    for row in &mut track {
        row.resize(points, None);
    }
    Ok(track)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comparison_counts_wrong_blobs_and_distances() {
        let reference =
            parse_point_track("frame,dot,u,v\n0,0,1,1\n0,1,10,10\n1,0,2,2\n1,1,,\n").unwrap();
        let v = |x: f64, y: f64| Some(Vector2::new(x, y));
        let ours = vec![
            vec![v(1.1, 1.0), v(10.0, 10.2)],
            vec![v(9.0, 2.0), v(11.0, 11.0)],
        ];
        let c = compare_tracks(&ours, &reference, 5.0);
        assert_eq!(c.frames, 2);
        assert_eq!(c.points, 2);
        // frame 1: point 0 is 7 px off, point 1 measured where the reference has none
        assert_eq!(c.wrong_frames, 1);
        assert_eq!(c.wrong_measurements, 2);
        assert_eq!(c.on_target_last, 0);
        assert!(
            (c.median_px.unwrap() - 0.1).abs() < 1e-9 || (c.median_px.unwrap() - 0.2).abs() < 1e-9
        );
        assert!(parse_point_track("frame,dot,u,v\n0,x,1,1\n").is_err());
    }
}
