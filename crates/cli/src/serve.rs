//! `trifocal-servo serve`: the live loop over standard input and output, one JSON object per
//! line, so that any robot stack (a ROS 2 node, a Python script, MoveIt Servo's twist input) can
//! drive a [`servo::LiveSession`].
//!
//! In:
//! - `{"type":"init","camera":{"fx":…,"fy":…,"cx":…,"cy":…,"width":…,"height":…},
//!   "initial":[[u,v],…],"desired":[[u,v],…],"method":"trifocal","params":{…}}`, with the
//!   optional `"ids":[…]` (integers), `"limits":{"linear":m/s,"angular":rad/s}`, `"max_dt":s` and
//!   `camera.distortion` (`{"model":"plumb_bob","coefficients":[k1,k2,p1,p2,k3]}` or
//!   `{"model":"visp","kud":…,"kdu":…}`). `params` is the method's own table (the keys of a
//!   scenario's `[trifocal]` table). Without `camera`, the `--camera FILE` calibration is used.
//!   Instead of points, `"tags":[{"id":7,"initial":[[u,v]×4],"desired":[[u,v]×4]},…]` (the
//!   four corners of each tag in the detector's order): corner c of tag t is point 4·t + c.
//! - `{"type":"frame","dt":0.033,"points":[[u,v] or null,…]}` in the order of init, or with
//!   `"ids":[…]` naming the points given (any subset, any order); in a tag session
//!   `"tags":[{"id":7,"corners":[[u,v]×4]},…]` (a tag not listed is lost; one the init did not
//!   name is ignored and listed in the reply's `unknown_tags`).
//!
//! Out, one line per input line (empty lines are ignored):
//! - after an init: `{"type":"ready","method":…,"points":n,"ids":[…],"warnings":[…],"notes":[…]}`
//!   (and `"tags":[…]` in a tag session); the notes say which route of Algorithm 1 ran;
//! - after a frame: `{"type":"twist","v":[…],"w":[…],"error_norm":x|null,"status":…}` with
//!   status `running`, `converged` (zero twist) or `failed` (zero twist, and a `reason`), and
//!   `mismatched`: the ids the robust estimator ignored, and `warning`: a fragile geometry
//!   (fewer than 8 points tracked, nearly collinear points, many mismatches), and `notes`: the
//!   method's notes since the previous reply (the third view deciding a planar target's plane),
//!   when there are any;
//! - a line that is not valid JSON, not a known message, or impossible (a frame before init,
//!   wrong point count, non-finite or far out-of-image pixels, a bad dt, a failed init):
//!   `{"type":"error","message":…,"v":[0,0,0],"w":[0,0,0]}`, and the session goes on (a failed
//!   init drops the previous session, so that the robot never servos to a stale goal).
//!
//! A line longer than [`MAX_LINE_BYTES`] is skipped without being held in memory (one error line).
//! Every line is flushed. End of input ends the process with exit code 0.

use anyhow::Context;
use geometry::{CalibratedCamera, Camera, Distortion};
use serde::{Deserialize, Serialize};
use servo::{
    live_params, FrameNotes, LiveOptions, LiveSession, LiveSetup, LiveStatus, Method, TwistLimits,
};
use std::io::{BufRead, Write};
use std::path::PathBuf;

mod tags;

use tags::{tag_frame, tag_init, TagFrame, TagInit};

/// Options of `trifocal-servo serve`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ServeArgs {
    /// The camera when init gives none: a ROS camera_info YAML or a ViSP XML camera file.
    #[arg(long, value_name = "FILE")]
    pub camera: Option<PathBuf>,
}

/// Why `serve` stopped before the end of its input.
#[derive(Debug)]
pub enum ServeFailure {
    /// The command line (the camera file): exit code 2.
    Input(anyhow::Error),
    /// Reading stdin or writing stdout: exit code 1.
    Io(anyhow::Error),
}

/// Runs the protocol on stdin/stdout until end of input.
pub fn run_serve(args: &ServeArgs) -> Result<(), ServeFailure> {
    let camera = match &args.camera {
        Some(path) => Some(
            CalibratedCamera::load(path)
                .map_err(|e| ServeFailure::Input(anyhow::Error::new(e).context("--camera")))?,
        ),
        None => None,
    };
    let mut server = Server::new(camera);
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let stdout = std::io::stdout();
    let mut output = stdout.lock();
    let mut line = Vec::with_capacity(4096);
    let mut reply = Vec::with_capacity(4096);
    loop {
        line.clear();
        let n = std::io::Read::take(&mut input, MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut line)
            .context("cannot read stdin")
            .map_err(ServeFailure::Io)?;
        if n == 0 {
            return Ok(());
        }
        reply.clear();
        if line.len() > MAX_LINE_BYTES && line.last() != Some(&b'\n') {
            // Too long to be a message: skip to its end, answer once, keep the session.
            skip_line(&mut input).map_err(ServeFailure::Io)?;
            server.too_long(&mut reply);
        } else {
            server.handle_line(&line, &mut reply);
        }
        if !reply.is_empty() {
            output
                .write_all(&reply)
                .and_then(|_| output.flush())
                .context("cannot write to stdout")
                .map_err(ServeFailure::Io)?;
        }
    }
}

/// A longer line is refused without being held in memory (an init of 10 000 points is ~0.4 MB).
pub const MAX_LINE_BYTES: usize = 4 << 20;

/// Reads and drops the rest of the current line.
fn skip_line(input: &mut impl BufRead) -> anyhow::Result<()> {
    loop {
        let buf = input.fill_buf().context("cannot read stdin")?;
        if buf.is_empty() {
            return Ok(());
        }
        match buf.iter().position(|b| *b == b'\n') {
            Some(i) => {
                input.consume(i + 1);
                return Ok(());
            }
            None => {
                let n = buf.len();
                input.consume(n);
            }
        }
    }
}

/// The protocol state: the camera from `--camera` and the current session.
pub struct Server {
    default_camera: Option<CalibratedCamera>,
    session: Option<LiveSession>,
    /// The tags of the session, when its init gave tags.
    tags: Option<Vec<u64>>,
    /// How many of the session's notes have been sent.
    notes_sent: usize,
    line: u64,
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum Message {
    Init(Init),
    Frame(Frame),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Init {
    #[serde(default)]
    camera: Option<CameraMsg>,
    #[serde(default)]
    initial: Option<Vec<[f64; 2]>>,
    #[serde(default)]
    desired: Option<Vec<[f64; 2]>>,
    /// Tags instead of points: four corners each, point id 4·id + corner.
    #[serde(default)]
    tags: Option<Vec<TagInit>>,
    #[serde(default = "default_method")]
    method: String,
    #[serde(default)]
    params: Option<serde_json::Value>,
    #[serde(default)]
    ids: Option<Vec<u64>>,
    #[serde(default)]
    limits: Option<Limits>,
    #[serde(default)]
    max_dt: Option<f64>,
}

fn default_method() -> String {
    Method::Trifocal.name().to_string()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraMsg {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    width: u32,
    height: u32,
    #[serde(default)]
    distortion: Option<DistortionMsg>,
}

#[derive(Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
enum DistortionMsg {
    None,
    PlumbBob { coefficients: Vec<f64> },
    Visp { kud: f64, kdu: f64 },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Limits {
    linear: f64,
    angular: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Frame {
    dt: f64,
    #[serde(default)]
    points: Option<Vec<Option<[f64; 2]>>>,
    #[serde(default)]
    ids: Option<Vec<u64>>,
    /// The tags detected in this image (a tag of the init not listed is lost).
    #[serde(default)]
    tags: Option<Vec<TagFrame>>,
}

#[derive(Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum Reply<'a> {
    Ready {
        method: &'a str,
        points: usize,
        ids: &'a [u64],
        #[serde(skip_serializing_if = "Option::is_none")]
        tags: Option<&'a [u64]>,
        warnings: &'a [String],
        notes: &'a [String],
    },
    Twist {
        v: [f64; 3],
        w: [f64; 3],
        error_norm: Option<f64>,
        status: &'static str,
        #[serde(skip_serializing_if = "Option::is_none")]
        reason: Option<&'a str>,
        #[serde(skip_serializing_if = "Vec::is_empty")]
        mismatched: Vec<u64>,
        #[serde(skip_serializing_if = "Option::is_none")]
        warning: Option<String>,
        /// Tags detected in the frame that the init did not name (ignored).
        #[serde(skip_serializing_if = "Vec::is_empty")]
        unknown_tags: Vec<u64>,
        /// Notes the method added since the previous reply (e.g. the third view deciding a
        /// planar target's plane).
        #[serde(skip_serializing_if = "<[String]>::is_empty")]
        notes: &'a [String],
    },
    Error {
        message: &'a str,
        v: [f64; 3],
        w: [f64; 3],
    },
}

impl Server {
    /// A server with no session yet; `default_camera` serves inits that give no camera (`serve --camera FILE`).
    pub fn new(default_camera: Option<CalibratedCamera>) -> Self {
        Server {
            default_camera,
            session: None,
            tags: None,
            notes_sent: 0,
            line: 0,
        }
    }

    /// Whether a session is set up.
    pub fn has_session(&self) -> bool {
        self.session.is_some()
    }

    /// Handles one input line (with or without its newline), appending the reply line to `out`;
    /// nothing for a blank line.
    pub fn handle_line(&mut self, line: &[u8], out: &mut Vec<u8>) {
        self.line += 1;
        let Ok(text) = std::str::from_utf8(line) else {
            return self.error(out, "not UTF-8 text".into());
        };
        let text = text.trim();
        if text.is_empty() {
            return;
        }
        let message: Message = match serde_json::from_str(text) {
            Ok(m) => m,
            Err(e) => return self.error(out, format!("invalid message: {e}")),
        };
        match message {
            Message::Init(init) => match self.init(init) {
                Ok(()) => {
                    let s = self.session.as_ref().expect("session just set");
                    self.notes_sent = s.notes().len();
                    write_reply(
                        out,
                        &Reply::Ready {
                            method: s.method_name(),
                            points: s.ids().len(),
                            ids: s.ids(),
                            tags: self.tags.as_deref(),
                            warnings: s.warnings(),
                            notes: s.notes(),
                        },
                    );
                }
                Err(message) => {
                    self.session = None;
                    self.tags = None;
                    self.error(out, format!("init: {message}"))
                }
            },
            Message::Frame(frame) => {
                let Some(session) = self.session.as_mut() else {
                    return self.error(out, "no session: send an init line first".into());
                };
                let mut unknown_tags = Vec::new();
                let result =
                    match (&frame.points, &frame.tags, &frame.ids, &self.tags) {
                        (Some(points), None, Some(ids), _) => {
                            session.frame_by_id(ids, points, frame.dt)
                        }
                        (Some(points), None, None, _) => session.frame(points, frame.dt),
                        (None, Some(tags), None, Some(known)) => {
                            match tag_frame(tags, known, &mut unknown_tags) {
                                Ok((ids, points)) => session.frame_by_id(&ids, &points, frame.dt),
                                Err(message) => {
                                    return self.error(out, format!("frame: {message}"))
                                }
                            }
                        }
                        (None, Some(_), None, None) => return self.error(
                            out,
                            "frame: \"tags\" in a session whose init gave points: send \"points\""
                                .into(),
                        ),
                        (None, Some(_), Some(_), _) => return self.error(
                            out,
                            "frame: \"ids\" and \"tags\" together: a tag's corners have their ids"
                                .into(),
                        ),
                        (Some(_), Some(_), _, _) | (None, None, _, _) => {
                            return self.error(
                                out,
                                "frame: give \"points\" or \"tags\" (one of the two)".into(),
                            )
                        }
                    };
                match result {
                    Ok(o) => {
                        let reason = match &o.status {
                            LiveStatus::Failed(r) => Some(r.as_str()),
                            _ => None,
                        };
                        let FrameNotes {
                            mismatched,
                            warning,
                        } = session.frame_notes(&o);
                        let notes = session.notes();
                        let new_notes = &notes[self.notes_sent.min(notes.len())..];
                        write_reply(
                            out,
                            &Reply::Twist {
                                v: o.twist.v.into(),
                                w: o.twist.w.into(),
                                error_norm: o.error_norm,
                                status: o.status.name(),
                                reason,
                                mismatched,
                                warning,
                                unknown_tags,
                                notes: new_notes,
                            },
                        );
                        self.notes_sent = notes.len();
                    }
                    Err(e) => self.error(out, format!("frame: {e}")),
                }
            }
        }
    }

    /// The reply to a line longer than [`MAX_LINE_BYTES`] (counted as one line).
    pub fn too_long(&mut self, out: &mut Vec<u8>) {
        self.line += 1;
        self.error(out, format!("line longer than {MAX_LINE_BYTES} bytes"));
    }

    fn error(&self, out: &mut Vec<u8>, message: String) {
        // 1e308 as 1e308, not 309 digits
        let message = format!("line {}: {}", self.line, geometry::short_numbers(&message));
        write_reply(
            out,
            &Reply::Error {
                message: &message,
                v: [0.0; 3],
                w: [0.0; 3],
            },
        );
    }

    fn init(&mut self, init: Init) -> Result<(), String> {
        let camera = match init.camera {
            Some(c) => camera_from_message(c)?,
            None => self
                .default_camera
                .clone()
                .ok_or("no camera: give \"camera\" or start serve with --camera FILE")?,
        };
        let method = Method::from_name(&init.method).map_err(|e| format!("method: {e}"))?;
        let params = live_params(method, init.params).map_err(|e| e.to_string())?;
        let mut options = LiveOptions::default();
        if let Some(l) = init.limits {
            options.limits = TwistLimits {
                linear: l.linear,
                angular: l.angular,
            };
        }
        if let Some(max_dt) = init.max_dt {
            options.max_dt = max_dt;
        }
        let (initial, desired, ids, tags) = match (init.initial, init.desired, init.tags) {
            (Some(initial), Some(desired), None) => (initial, desired, init.ids, None),
            (None, None, Some(tags)) => {
                if init.ids.is_some() {
                    return Err("\"ids\" and \"tags\" together: a tag's corners have their ids (4·id + corner)".into());
                }
                let (initial, desired, ids, tags) = tag_init(&tags)?;
                (initial, desired, Some(ids), Some(tags))
            }
            (_, _, Some(_)) => {
                return Err("give \"initial\" and \"desired\" points, or \"tags\", not both".into())
            }
            _ => return Err("give \"initial\" and \"desired\" (points), or \"tags\"".into()),
        };
        let session = LiveSession::new(&LiveSetup {
            camera: &camera,
            initial: &initial,
            desired: &desired,
            ids: ids.as_deref(),
            method,
            params: &params,
            options,
        })
        .map_err(|e| e.to_string())?;
        self.session = Some(session);
        self.tags = tags;
        Ok(())
    }
}

fn camera_from_message(c: CameraMsg) -> Result<CalibratedCamera, String> {
    let distortion = match c.distortion {
        None | Some(DistortionMsg::None) => Ok(Distortion::None),
        Some(DistortionMsg::PlumbBob { coefficients }) => Distortion::plumb_bob(&coefficients),
        Some(DistortionMsg::Visp { kud, kdu }) => Ok(Distortion::Visp { kud, kdu }),
    };
    let camera = Camera::new(c.fx, c.fy, c.cx, c.cy, c.width, c.height);
    distortion
        .and_then(|d| CalibratedCamera::checked(camera, d))
        .map_err(|e| format!("camera.{e}"))
}

fn write_reply(out: &mut Vec<u8>, reply: &Reply<'_>) {
    let start = out.len();
    if serde_json::to_writer(&mut *out, reply).is_err() {
        // Unreachable for these plain structs; still, never a panic and never a silent frame.
        out.truncate(start);
        out.extend_from_slice(
            br#"{"type":"error","message":"cannot serialize the reply","v":[0,0,0],"w":[0,0,0]}"#,
        );
    }
    out.push(b'\n');
}
