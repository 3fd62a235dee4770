//! End-to-end tests of `trifocal-servo serve`: a client closes the loop through the binary (a
//! simulated camera sends frames, the returned twists move it) and converges as `simulate` does;
//! malformed lines, empty lines, lost points and huge numbers in between do not lose the session.

use geometry::{Pose, Twist, Vec3};
use serde_json::{json, Value};
use sim::{PixelSigma, RunOptions, Scenario, Session, Simulator};
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

struct Client {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Client {
    fn spawn(args: &[&str]) -> Client {
        let mut child = Command::new(env!("CARGO_BIN_EXE_trifocal-servo"))
            .arg("serve")
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn trifocal-servo serve");
        let stdin = child.stdin.take().unwrap();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        Client {
            child,
            stdin,
            stdout,
        }
    }

    fn send_raw(&mut self, line: &[u8]) {
        self.stdin.write_all(line).unwrap();
        self.stdin.write_all(b"\n").unwrap();
        self.stdin.flush().unwrap();
    }

    /// Sends a line and reads the one reply line.
    fn call_raw(&mut self, line: &[u8]) -> Value {
        self.send_raw(line);
        let mut reply = String::new();
        self.stdout.read_line(&mut reply).unwrap();
        assert!(reply.ends_with('\n'), "reply not a whole line: {reply:?}");
        serde_json::from_str(&reply).unwrap_or_else(|e| panic!("reply {reply:?}: {e}"))
    }

    fn call(&mut self, message: &Value) -> Value {
        self.call_raw(message.to_string().as_bytes())
    }

    /// Closes stdin and returns the exit code and stderr.
    fn finish(self) -> (Option<i32>, String) {
        let Client {
            child,
            stdin,
            stdout,
        } = self;
        drop(stdin);
        drop(stdout);
        let out = child.wait_with_output().unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into(),
        )
    }
}

fn pixels(sim: &Simulator) -> Vec<Value> {
    sim.project()
        .iter()
        .map(|p| json!([p.pixel.x, p.pixel.y]))
        .collect()
}

fn init_message(scenario: &Scenario) -> Value {
    let c = scenario.camera;
    let mut sim = Simulator::from_scenario(scenario);
    let initial = pixels(&sim);
    sim.desired_from_current = Pose::identity();
    let desired = pixels(&sim);
    json!({"type": "init",
        "camera": {"fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy, "width": c.width, "height": c.height},
        "initial": initial, "desired": desired, "method": "trifocal", "params": {}})
}

fn twist_of(reply: &Value) -> Twist {
    let v: [f64; 3] = serde_json::from_value(reply["v"].clone()).expect("v");
    let w: [f64; 3] = serde_json::from_value(reply["w"].clone()).expect("w");
    let t = Twist::new(Vec3::from(v), Vec3::from(w));
    assert!(t.is_finite(), "{reply}");
    t
}

fn assert_error_with_zero_twist(reply: &Value) {
    assert_eq!(reply["type"], "error", "{reply}");
    assert!(reply["message"].as_str().is_some_and(|m| !m.contains('\n')));
    assert_eq!(twist_of(reply), Twist::ZERO);
}

struct Outcome {
    /// Frames until the first converged reply.
    converged_at: Option<usize>,
    final_pose: Pose,
}

/// Runs the loop; before frame k, `between(k, client)` may send other lines.
fn close_loop(
    client: &mut Client,
    scenario: &Scenario,
    mut between: impl FnMut(usize, &mut Client),
    mut fault: impl FnMut(usize, &mut Vec<Value>),
) -> Outcome {
    let mut sim = Simulator::from_scenario(scenario);
    let dt = scenario.servo.dt;
    for k in 0..=scenario.servo.max_iterations {
        between(k, client);
        let mut points = pixels(&sim);
        fault(k, &mut points);
        let reply = client.call(&json!({"type": "frame", "dt": dt, "points": points}));
        assert_eq!(reply["type"], "twist", "frame {k}: {reply}");
        let twist = twist_of(&reply);
        if reply["status"] == "converged" {
            assert_eq!(twist, Twist::ZERO);
            return Outcome {
                converged_at: Some(k),
                final_pose: sim.desired_from_current,
            };
        }
        sim.apply(&twist, dt);
    }
    Outcome {
        converged_at: None,
        final_pose: sim.desired_from_current,
    }
}

/// `simulate`'s noise-free run of the trifocal law on a scenario.
fn simulate(scenario: &Scenario) -> results::RunResult {
    let session = Session::new(scenario, RunOptions::new(PixelSigma::ZERO, 1));
    let mut law = session.build_controller(servo::Method::Trifocal).unwrap();
    session.run(law.as_mut())
}

/// Closes the loop through serve (init already answered) and checks it converges as `simulate`
/// did: the same law on the same images, the same number of iterations to one step and the same
/// final error.
fn assert_converges_as_simulate(
    client: &mut Client,
    scenario: &Scenario,
    reference: &results::RunResult,
) {
    let o = close_loop(client, scenario, |_, _| {}, |_, _| {});
    let k = o.converged_at.expect("converged through serve");
    eprintln!(
        "{}: serve converged at frame {k} ({:.4} mm, {:.4}°), simulate at iteration {} ({:.4} mm, {:.4}°)",
        scenario.name,
        o.final_pose.translation.norm() * 1e3,
        o.final_pose.thetau().norm().to_degrees(),
        reference.summary.iterations,
        reference.summary.final_translation_error_m * 1e3,
        reference.summary.final_rotation_error_deg
    );
    assert!(
        k.abs_diff(reference.summary.iterations) <= 1,
        "serve {k} vs simulate {}",
        reference.summary.iterations
    );
    assert!(o.final_pose.translation.norm() < 1e-3);
    assert!(o.final_pose.thetau().norm().to_degrees() < 0.1);
    assert!(
        (o.final_pose.translation.norm() - reference.summary.final_translation_error_m).abs()
            < 1e-4
    );
}

#[test]
fn a_client_converges_through_serve_as_simulate_does() {
    let scenario = Scenario::default_builtin().unwrap();
    let reference = simulate(&scenario);
    assert!(reference.summary.converged);
    let mut client = Client::spawn(&[]);
    let ready = client.call(&init_message(&scenario));
    assert_eq!(ready["type"], "ready", "{ready}");
    assert_eq!(ready["points"], 9);
    assert_converges_as_simulate(&mut client, &scenario, &reference);
    let (code, stderr) = client.finish();
    assert_eq!(code, Some(0), "{stderr}");
}

/// A planar target (the shipped 25-dot sheet): serve takes the planar route, says so in the
/// ready line, and converges as simulate does.
#[test]
fn a_planar_init_converges_through_serve_as_simulate_does() {
    let scenario = Scenario::builtin("planar-target").unwrap();
    let reference = simulate(&scenario);
    assert!(reference.summary.converged, "{:?}", reference.summary);
    assert!(reference
        .summary
        .notes
        .iter()
        .any(|n| n.starts_with("route: planar")));
    let mut client = Client::spawn(&[]);
    let ready = client.call(&init_message(&scenario));
    assert_eq!(ready["type"], "ready", "{ready}");
    let notes = ready["notes"].as_array().unwrap();
    assert!(
        notes
            .iter()
            .any(|n| n.as_str().unwrap().starts_with("route: planar")),
        "{ready}"
    );
    assert_converges_as_simulate(&mut client, &scenario, &reference);
    assert_eq!(client.finish().0, Some(0));
}

/// Tags as points: two tags on the planar target's sheet, their corners named 4·id + corner;
/// frames list the detected tags (one of them missing for a while, a tag the init did not name
/// ignored and reported); the session converges like simulate on the same corners.
#[test]
fn tag_ids_are_point_ids() {
    let mut scenario = Scenario::builtin("planar-target").unwrap();
    // Tags 3 and 8, 8 cm squares on the sheet (normal [0, -0.5, 0.866]) left and right of centre.
    let (u, v) = (Vec3::x(), Vec3::new(0.0, 0.75f64.sqrt(), 0.5));
    let centre = Vec3::new(0.0, 0.0, 0.9);
    let square = |c: Vec3| -> Vec<Vec3> {
        [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
            .iter()
            .map(|[a, b]| c + u * (0.04 * a) + v * (0.04 * b))
            .collect()
    };
    scenario.points = [square(centre - u * 0.12), square(centre + u * 0.12)].concat();
    let reference = simulate(&scenario);
    assert!(reference.summary.converged, "{:?}", reference.summary);

    let mut sim = Simulator::from_scenario(&scenario);
    let initial = pixels(&sim);
    sim.desired_from_current = Pose::identity();
    let desired = pixels(&sim);
    let tag = |id: u64, k: usize, px: &[Value]| json!({"id": id, "initial": &px[4 * k..4 * k + 4], "desired": &desired[4 * k..4 * k + 4]});
    let c = scenario.camera;
    let init = json!({"type": "init",
        "camera": {"fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy, "width": c.width, "height": c.height},
        "tags": [tag(3, 0, &initial), tag(8, 1, &initial)], "params": {}});
    let mut client = Client::spawn(&[]);
    let ready = client.call(&init);
    assert_eq!(ready["type"], "ready", "{ready}");
    assert_eq!(ready["ids"], json!([12, 13, 14, 15, 32, 33, 34, 35]));
    assert_eq!(ready["tags"], json!([3, 8]));

    let mut sim = Simulator::from_scenario(&scenario);
    let dt = scenario.servo.dt;
    let mut converged_at = None;
    for k in 0..=scenario.servo.max_iterations {
        let px = pixels(&sim);
        let mut tags = vec![json!({"id": 3, "corners": &px[0..4]})];
        // tag 8 undetected in frames 30–39; a stray tag 99 in view from frame 50 on
        if !(30..40).contains(&k) {
            tags.push(json!({"id": 8, "corners": &px[4..8]}));
        }
        if k >= 50 {
            tags.push(json!({"id": 99, "corners": &px[0..4]}));
        }
        let reply = client.call(&json!({"type": "frame", "dt": dt, "tags": tags}));
        assert_eq!(reply["type"], "twist", "frame {k}: {reply}");
        if k >= 50 {
            assert_eq!(reply["unknown_tags"], json!([99]), "{reply}");
        }
        if reply["status"] == "converged" {
            converged_at = Some(k);
            break;
        }
        sim.apply(&twist_of(&reply), dt);
    }
    assert!(
        converged_at.is_some(),
        "did not converge through serve with tags"
    );
    assert!(sim.desired_from_current.translation.norm() < 1e-3);
    assert!(sim.desired_from_current.thetau().norm().to_degrees() < 0.1);
    // a tag frame in a points session, and points with tags, are one-line errors
    let both = client.call(&json!({"type": "frame", "dt": dt, "tags": [], "points": []}));
    assert_error_with_zero_twist(&both);
    assert_eq!(client.finish().0, Some(0));
    let mut client = Client::spawn(&[]);
    assert_eq!(client.call(&init_message(&scenario))["type"], "ready");
    let r = client.call(&json!({"type": "frame", "dt": dt, "tags": [{"id": 3, "corners": [[1, 2], [3, 4], [5, 6], [7, 8]]}]}));
    assert_error_with_zero_twist(&r);
    assert!(
        r["message"].as_str().unwrap().contains("init gave points"),
        "{r}"
    );
    assert_eq!(client.finish().0, Some(0));
}

#[test]
fn the_session_survives_garbage_between_frames() {
    let scenario = Scenario::default_builtin().unwrap();
    let mut client = Client::spawn(&[]);
    // Garbage before init, and a frame before init.
    assert_error_with_zero_twist(&client.call_raw(b"\x00\xff binary"));
    assert_error_with_zero_twist(&client.call(&json!({"type": "frame", "dt": 0.03, "points": []})));
    assert_eq!(client.call(&init_message(&scenario))["type"], "ready");
    let huge = format!(
        r#"{{"type":"frame","dt":0.033,"points":[{}]}}"#,
        ["[1e300,5]"; 9].join(",")
    );
    let o = close_loop(
        &mut client,
        &scenario,
        |k, c| match k % 7 {
            1 => assert_error_with_zero_twist(&c.call_raw(b"{not json")),
            2 => {
                // An empty line gets no reply: the next call reads the next frame's.
                c.send_raw(b"");
                c.send_raw(b"   \t");
            }
            3 => assert_error_with_zero_twist(
                &c.call_raw(br#"{"type":"frame","dt":0.033,"points":[[1e999,2]]}"#),
            ),
            4 => assert_error_with_zero_twist(&c.call_raw(huge.as_bytes())),
            5 => assert_error_with_zero_twist(
                &c.call_raw(br#"{"type":"frame","dt":-1,"points":[]}"#),
            ),
            6 => assert_error_with_zero_twist(&c.call_raw(br#"{"type":"dance"}"#)),
            0 if k == 14 => {
                // A line too long to hold: one error, the session kept.
                let r = c.call_raw(&vec![b'['; trifocal_servo::MAX_LINE_BYTES + 10]);
                assert_error_with_zero_twist(&r);
                assert!(
                    r["message"].as_str().unwrap().contains("longer than"),
                    "{r}"
                );
            }
            _ => {}
        },
        |k, points| {
            // Two of nine points lost for 100 frames, and one more now and then.
            if (30..130).contains(&k) {
                points[2] = Value::Null;
                points[7] = Value::Null;
            }
            if k % 11 == 0 {
                points[4] = Value::Null;
            }
        },
    );
    assert!(o.converged_at.is_some(), "did not converge");
    assert!(o.final_pose.translation.norm() < 1e-3);
    // Too few points is a failed step with a zero twist and a reason, not an error line.
    let r = client.call(&json!({"type": "frame", "dt": 0.03, "points": [[1, 2], null, null, null, null, null, null, null, null]}));
    assert_eq!(r["status"], "failed", "{r}");
    assert!(r["reason"].as_str().unwrap().contains("at least 6"), "{r}");
    assert_eq!(twist_of(&r), Twist::ZERO);
    let (code, stderr) = client.finish();
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
}

#[test]
fn the_camera_may_come_from_a_calibration_file() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("serve-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("camera.yaml");
    std::fs::write(
        &file,
        "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [700, 0, 320, 0, 700, 240, 0, 0, 1]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n",
    )
    .unwrap();
    let scenario = Scenario::default_builtin().unwrap();
    let mut client = Client::spawn(&["--camera", file.to_str().unwrap()]);
    let mut init = init_message(&scenario);
    init.as_object_mut().unwrap().remove("camera");
    assert_eq!(client.call(&init)["type"], "ready");
    let o = close_loop(&mut client, &scenario, |_, _| {}, |_, _| {});
    assert!(o.converged_at.is_some());
    assert_eq!(client.finish().0, Some(0));

    // A bad file is a one-line error naming it, exit code 2.
    let bad = dir.join("bad.yaml");
    std::fs::write(&bad, "image_width: -3\n").unwrap();
    let (code, stderr) = Client::spawn(&["--camera", bad.to_str().unwrap()]).finish();
    assert_eq!(code, Some(2));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("bad.yaml: image_width"), "{stderr}");
}

#[test]
fn frames_by_id_work() {
    let scenario = Scenario::default_builtin().unwrap();
    let mut client = Client::spawn(&[]);
    // With ids: the points given by id, in any order, some left out.
    let mut init = init_message(&scenario);
    init["ids"] = json!([10, 11, 12, 13, 14, 15, 16, 17, 18]);
    assert_eq!(
        client.call(&init)["ids"],
        json!([10, 11, 12, 13, 14, 15, 16, 17, 18])
    );
    let sim = Simulator::from_scenario(&scenario);
    let px = pixels(&sim);
    let ids: Vec<u64> = vec![18, 16, 15, 14, 13, 12, 11, 10];
    let points: Vec<Value> = ids.iter().map(|i| px[*i as usize - 10].clone()).collect();
    let r = client.call(&json!({"type": "frame", "dt": 0.033, "ids": ids, "points": points}));
    assert_eq!(r["status"], "running", "{r}");
    assert!(twist_of(&r).v.norm() > 0.0);
    let r = client.call(&json!({"type": "frame", "dt": 0.033, "ids": [99], "points": [[1, 2]]}));
    assert_error_with_zero_twist(&r);
    assert!(
        r["message"]
            .as_str()
            .unwrap()
            .contains("unknown point id 99"),
        "{r}"
    );
    assert_eq!(client.finish().0, Some(0));
}
