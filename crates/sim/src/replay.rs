//! A dry run of the controller on recorded footage: the points a tracker followed through a
//! real image sequence, frames I and D of it as the initial and desired images of Algorithm 1,
//! and every frame as the "current" image of one control step. Nothing moves: each row says
//! what the law would command at that frame (the twist, saturated as `serve` sends it), its task
//! error and d̂*, and the relative pose ᶜM_d its estimate of T(t) implies (θu of cRd and the
//! direction of ctd, see [`servo::Controller::estimated_current_from_desired`]). Given the
//! camera's true pose in some frame of the scene for each image (ViSP's vpPoseVector ᶜM_o, e.g.
//! from its model-based tracker), each row also holds the true relative rotation and the angles
//! between the estimate and the truth.
//!
//! The session is [`servo::LiveSession`], the one `serve` runs: the same set-up checks (planar
//! or collinear points refused, warnings), the same lens undistortion, lost points left out.

use geometry::{thetau_of, CalibratedCamera, Pose};
use nalgebra::Vector2;
use results::{FrameStatus, ReferenceRow, ReplayResult, ReplayRow, ReplaySummary};
use servo::{LiveOptions, LiveSession, LiveSetup, LiveStatus, Method, MethodParams};
use thiserror::Error;

/// Why a replay cannot run.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// A frame number outside the sequence.
    #[error("{which} frame {frame} is outside the sequence (frames 0 to {last})")]
    FrameOutside {
        /// `initial` or `desired`.
        which: &'static str,
        /// The frame asked for.
        frame: usize,
        /// The last frame of the sequence.
        last: usize,
    },
    /// Too few points are tracked in both frames I and D.
    #[error(
        "only {common} points are tracked in both the initial frame {initial} and the desired frame {desired}; the trifocal law needs at least {needed}"
    )]
    TooFewPoints {
        /// Points tracked in both frames.
        common: usize,
        /// Points needed.
        needed: usize,
        /// Frame I.
        initial: usize,
        /// Frame D.
        desired: usize,
    },
    /// The controller refused the initial and desired images.
    #[error("setting up the controller on frames {initial} and {desired}: {reason}")]
    Setup {
        /// Frame I.
        initial: usize,
        /// Frame D.
        desired: usize,
        /// What the set-up said.
        reason: String,
    },
    /// The reference poses lack the desired frame's (every relative pose needs it).
    #[error("the reference poses have no pose for the desired frame {0}")]
    NoReferenceAtDesired(usize),
    /// A bad setting.
    #[error("{name}: {reason}")]
    Parameter {
        /// The setting.
        name: &'static str,
        /// Why.
        reason: String,
    },
}

/// What a replay runs on.
#[derive(Debug, Clone, Copy)]
pub struct ReplayInput<'a> {
    /// The camera the footage was taken with.
    pub camera: &'a CalibratedCamera,
    /// `tracks[k][id]`: the pixel of point `id` in frame k, None while it is not tracked.
    pub tracks: &'a [Vec<Option<Vector2<f64>>>],
    /// Frame I (the initial image of Algorithm 1).
    pub initial_frame: usize,
    /// Frame D (the desired image).
    pub desired_frame: usize,
    /// The time between two frames (s): the law's d̂* adapts over it (eq. 36).
    pub dt: f64,
    /// The trifocal law's parameters.
    pub params: &'a MethodParams,
    /// The true pose ᶜM_o of the camera in each frame (in any fixed frame of the scene), if known.
    pub reference_poses: Option<&'a [Option<Pose>]>,
}

/// Frames whose true translation ‖ctd‖ is below this fraction of the largest one over the
/// sequence have no direction difference: the direction of a translation that small is noise.
pub const MIN_TRANSLATION_FRACTION: f64 = 0.1;

/// The points of the trifocal law at least.
const MIN_POINTS: usize = 8;

/// Robust weights below this mark a point as mismatched.
const MISMATCH_WEIGHT: f64 = 0.1;

/// Replays the sequence (see the module's documentation).
pub fn replay(input: &ReplayInput<'_>) -> Result<ReplayResult, ReplayError> {
    let frames = input.tracks.len();
    let last = frames.saturating_sub(1);
    for (which, frame) in [
        ("initial", input.initial_frame),
        ("desired", input.desired_frame),
    ] {
        if frame >= frames {
            return Err(ReplayError::FrameOutside { which, frame, last });
        }
    }
    if input.initial_frame == input.desired_frame {
        return Err(ReplayError::Parameter {
            name: "desired frame",
            reason: format!(
                "must differ from the initial frame (both are {})",
                input.initial_frame
            ),
        });
    }
    if !(input.dt.is_finite() && input.dt > 0.0 && input.dt <= 1.0) {
        return Err(ReplayError::Parameter {
            name: "dt",
            reason: format!("must be in (0, 1] s (got {})", input.dt),
        });
    }
    let (i_frame, d_frame) = (input.initial_frame, input.desired_frame);
    let at = |k: usize, id: usize| input.tracks[k].get(id).copied().flatten();
    let n_ids = input.tracks.iter().map(Vec::len).max().unwrap_or(0);
    let ids: Vec<usize> = (0..n_ids)
        .filter(|&id| at(i_frame, id).is_some() && at(d_frame, id).is_some())
        .collect();
    if ids.len() < MIN_POINTS {
        return Err(ReplayError::TooFewPoints {
            common: ids.len(),
            needed: MIN_POINTS,
            initial: i_frame,
            desired: d_frame,
        });
    }
    let pixel = |p: Vector2<f64>| [p.x, p.y];
    let initial: Vec<[f64; 2]> = ids
        .iter()
        .map(|&id| pixel(at(i_frame, id).unwrap()))
        .collect();
    let desired: Vec<[f64; 2]> = ids
        .iter()
        .map(|&id| pixel(at(d_frame, id).unwrap()))
        .collect();
    let setup_ids: Vec<u64> = ids.iter().map(|&id| id as u64).collect();
    let mut session = LiveSession::new(&LiveSetup {
        camera: input.camera,
        initial: &initial,
        desired: &desired,
        ids: Some(&setup_ids),
        method: Method::Trifocal,
        params: input.params,
        options: LiveOptions::default(),
    })
    .map_err(|e| ReplayError::Setup {
        initial: i_frame,
        desired: d_frame,
        reason: e.to_string(),
    })?;

    let truth = match input.reference_poses {
        Some(poses) => Some(relative_truth(poses, frames, d_frame)?),
        None => None,
    };
    let largest_translation = truth.as_ref().map(|t| {
        t.iter()
            .flatten()
            .map(|p| p.translation.norm())
            .fold(0.0, f64::max)
    });

    let mut rows = Vec::with_capacity(frames);
    let mut pixels = Vec::with_capacity(frames);
    let mut points: Vec<Option<[f64; 2]>> = vec![None; ids.len()];
    for k in 0..frames {
        let mut frame_pixels = Vec::with_capacity(ids.len());
        for (slot, &id) in points.iter_mut().zip(&ids) {
            let p = at(k, id);
            frame_pixels.push(p);
            *slot = p.map(pixel);
        }
        pixels.push(frame_pixels);
        let tracked = points.iter().flatten().count();
        let out = session.frame(&points, input.dt);
        let mut row = ReplayRow {
            frame: k,
            status: FrameStatus::Failed(String::new()),
            error_norm: None,
            error: Vec::new(),
            d_hat: None,
            twist: None,
            thetau_deg: None,
            direction: None,
            tracked,
            mismatched: 0,
            reference: None,
        };
        let estimate = match out {
            Err(e) => {
                row.status = FrameStatus::Failed(e.to_string());
                None
            }
            Ok(out) => match out.status {
                LiveStatus::Failed(reason) => {
                    row.status = FrameStatus::Failed(reason);
                    None
                }
                status => {
                    row.status = if status == LiveStatus::Converged {
                        FrameStatus::Converged
                    } else {
                        FrameStatus::Running
                    };
                    row.error_norm = out.error_norm;
                    row.error = session.error().to_vec();
                    row.d_hat = session.distance_estimate().filter(|d| d.is_finite());
                    row.twist = Some(out.twist);
                    row.mismatched = session.suspected_mismatches(MISMATCH_WEIGHT).count();
                    session
                        .estimated_current_from_desired()
                        .filter(|p| p.translation.iter().all(|x| x.is_finite()))
                }
            },
        };
        if let Some(e) = &estimate {
            row.thetau_deg = Some(thetau_of(&e.rotation).map(f64::to_degrees));
            row.direction = e.translation.try_normalize(1e-12);
        }
        if let Some(true_pose) = truth.as_ref().and_then(|t| t[k]) {
            let big_enough = largest_translation.is_some_and(|m| {
                true_pose.translation.norm() >= MIN_TRANSLATION_FRACTION * m && m > 0.0
            });
            row.reference = Some(ReferenceRow {
                thetau_deg: thetau_of(&true_pose.rotation).map(f64::to_degrees),
                rot_diff_deg: estimate.as_ref().map(|e| {
                    thetau_of(&(e.rotation * true_pose.rotation.inverse()))
                        .norm()
                        .to_degrees()
                }),
                dir_diff_deg: match (row.direction, big_enough) {
                    (Some(d), true) => Some(
                        d.dot(&true_pose.translation.normalize())
                            .clamp(-1.0, 1.0)
                            .acos()
                            .to_degrees(),
                    ),
                    _ => None,
                },
            });
        }
        rows.push(row);
    }

    let column = |f: fn(&ReferenceRow) -> Option<f64>| -> Vec<f64> {
        rows.iter()
            .filter_map(|r| r.reference.as_ref().and_then(f))
            .collect()
    };
    let (rot, dir) = (column(|r| r.rot_diff_deg), column(|r| r.dir_diff_deg));
    let summary = ReplaySummary {
        frames,
        initial_frame: i_frame,
        desired_frame: d_frame,
        ids,
        failed_frames: rows
            .iter()
            .filter(|r| matches!(r.status, FrameStatus::Failed(_)))
            .count(),
        converged_frames: rows
            .iter()
            .filter(|r| r.status == FrameStatus::Converged)
            .count(),
        warnings: session.warnings().to_vec(),
        notes: session.notes().to_vec(),
        median_rot_diff_deg: quantile(&rot, 0.5),
        p95_rot_diff_deg: quantile(&rot, 0.95),
        median_dir_diff_deg: quantile(&dir, 0.5),
        p95_dir_diff_deg: quantile(&dir, 0.95),
        reference_rotation_deg: truth
            .as_ref()
            .and_then(|t| t[i_frame])
            .map(|p| thetau_of(&p.rotation).norm().to_degrees()),
    };
    Ok(ReplayResult {
        rows,
        summary,
        pixels,
        image_size: (input.camera.camera.width, input.camera.camera.height),
        dt: input.dt,
    })
}

/// ᶜM_d of each frame from the poses ᶜM_o: cRd = cRo dRoᵀ, ctd = cto − cRd dto.
fn relative_truth(
    poses: &[Option<Pose>],
    frames: usize,
    desired: usize,
) -> Result<Vec<Option<Pose>>, ReplayError> {
    let d = poses
        .get(desired)
        .copied()
        .flatten()
        .ok_or(ReplayError::NoReferenceAtDesired(desired))?;
    let object_from_desired = d.inverse();
    Ok((0..frames)
        .map(|k| {
            poses
                .get(k)
                .copied()
                .flatten()
                .map(|c| c.compose(&object_from_desired))
        })
        .collect())
}

/// The q-quantile (nearest rank) of `values`, None when empty.
fn quantile(values: &[f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[rank - 1])
}

#[cfg(test)]
mod tests;
