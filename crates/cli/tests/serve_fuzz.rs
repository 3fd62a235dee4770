//! Property tests of the `serve` protocol handler: random bytes, random JSON and random frames
//! (lost points, huge or non-finite numbers, wrong counts) never panic it, and every non-blank
//! line gets exactly one reply line of valid JSON whose twist is finite.

use proptest::prelude::*;
use serde_json::{json, Value};
use trifocal_servo::Server;

const INIT: &str = r#"{"type":"init","camera":{"fx":700,"fy":700,"cx":320,"cy":240,"width":640,"height":480},
"initial":[[320.68,459.94],[478.42,473.11],[636.69,486.16],[311.71,310.08],[465.68,323.18],[620.12,336.28],[302.11,155.99],[451.07,168.34],[604.65,182.43]],
"desired":[[203.33,123.33],[320.0,140.0],[460.0,100.0],[220.0,240.0],[320.0,240.0],[436.67,240.0],[180.0,380.0],[320.0,356.67],[420.0,340.0]]}"#;

/// Checks the reply to one line: one line, JSON, a known type, a finite twist when there is one.
fn check_reply(line: &[u8], out: &[u8]) -> Result<(), TestCaseError> {
    let blank = std::str::from_utf8(line).is_ok_and(|s| s.trim().is_empty());
    if blank {
        prop_assert!(out.is_empty());
        return Ok(());
    }
    prop_assert_eq!(out.iter().filter(|b| **b == b'\n').count(), 1);
    prop_assert_eq!(out.last(), Some(&b'\n'));
    let reply: Value =
        serde_json::from_slice(out).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let kind = reply["type"].as_str().unwrap_or("");
    prop_assert!(["ready", "twist", "error"].contains(&kind), "{}", reply);
    // Numbers in messages are short (1e308, not 309 digits).
    if let Some(message) = reply["message"].as_str() {
        let longest = message
            .split(|c: char| !c.is_ascii_digit())
            .map(str::len)
            .max();
        prop_assert!(longest.unwrap_or(0) <= 20, "{}", message);
    }
    if kind != "ready" {
        for key in ["v", "w"] {
            let xs = reply[key].as_array().expect("twist component");
            prop_assert_eq!(xs.len(), 3);
            prop_assert!(
                xs.iter().all(|x| x.as_f64().is_some_and(f64::is_finite)),
                "{}",
                reply
            );
        }
    }
    Ok(())
}

fn session() -> Server {
    let mut s = Server::new(None);
    let mut out = Vec::new();
    s.handle_line(INIT.replace('\n', "").as_bytes(), &mut out);
    assert!(s.has_session(), "{}", String::from_utf8_lossy(&out));
    s
}

fn any_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        any::<f64>().prop_map(|x| json!(x)),
        any::<i64>().prop_map(Value::from),
        "[a-z_]{0,8}".prop_map(Value::from),
        prop_oneof![Just("init"), Just("frame"), Just("type")].prop_map(Value::from),
    ];
    leaf.prop_recursive(4, 48, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..10).prop_map(Value::Array),
            prop::collection::btree_map(
                prop_oneof![
                    Just("type".to_string()),
                    Just("points".to_string()),
                    Just("dt".to_string()),
                    Just("ids".to_string()),
                    "[a-z]{1,6}"
                ],
                inner,
                0..6
            )
            .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

/// Frames that are almost right: random pixels anywhere (huge and tiny included), lost points,
/// sometimes the wrong count, random dt, sometimes ids.
fn near_frames() -> impl Strategy<Value = String> {
    let coord = prop_oneof![-800.0..1500.0f64, any::<f64>(), Just(1e308), Just(-0.0),];
    let point = prop::option::weighted(0.85, (coord.clone(), coord));
    (
        prop::collection::vec(point, 0..12),
        prop_oneof![0.0..0.1f64, any::<f64>()],
        any::<bool>(),
    )
        .prop_map(|(points, dt, with_ids)| {
            let pts: Vec<Value> = points
                .iter()
                .map(|p| match p {
                    Some((u, v)) => json!([u, v]),
                    None => Value::Null,
                })
                .collect();
            let mut frame = json!({"type": "frame", "dt": dt, "points": pts});
            if with_ids {
                frame["ids"] = json!((0..points.len() as u64).rev().collect::<Vec<_>>());
            }
            frame.to_string()
        })
}

/// Init lines with random point sets (degenerate ones included: duplicates, lines, huge values),
/// cameras and parameters.
fn random_inits() -> impl Strategy<Value = String> {
    let coord = prop_oneof![
        4 => 0.0..640.0f64,
        1 => any::<f64>(),
        1 => Just(320.0),
    ];
    let points = prop::collection::vec((coord.clone(), coord), 0..14);
    (
        points.clone(),
        points,
        prop_oneof![Just(700.0), any::<f64>()],
        prop_oneof![
            Just(json!({})),
            Just(json!({"k1": -1})),
            Just(json!({"robust": false})),
            Just(json!({"nope": 1}))
        ],
    )
        .prop_map(|(initial, desired, f, params)| {
            let px = |p: &Vec<(f64, f64)>| p.iter().map(|(u, v)| json!([u, v])).collect::<Vec<_>>();
            json!({"type": "init",
                "camera": {"fx": f, "fy": 700, "cx": 320, "cy": 240, "width": 640, "height": 480},
                "initial": px(&initial), "desired": px(&desired), "params": params})
            .to_string()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn random_inits_get_ready_or_error(lines in prop::collection::vec(random_inits(), 1..4)) {
        let mut s = Server::new(None);
        for line in lines {
            let mut out = Vec::new();
            s.handle_line(line.as_bytes(), &mut out);
            check_reply(line.as_bytes(), &out)?;
            let frame = r#"{"type":"frame","dt":0.03,"points":[[1,2],[3,4],[5,6],[7,8],[9,10],[11,12],[13,14],[15,16],[17,18]]}"#;
            out.clear();
            s.handle_line(frame.as_bytes(), &mut out);
            check_reply(frame.as_bytes(), &out)?;
        }
    }

    #[test]
    fn random_bytes_get_one_error_line(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let mut s = session();
        let line: Vec<u8> = bytes.into_iter().filter(|b| *b != b'\n').collect();
        let mut out = Vec::new();
        s.handle_line(&line, &mut out);
        check_reply(&line, &out)?;
    }

    #[test]
    fn random_json_never_panics(values in prop::collection::vec(any_json(), 1..8)) {
        let mut s = session();
        for v in values {
            let line = v.to_string();
            let mut out = Vec::new();
            s.handle_line(line.as_bytes(), &mut out);
            check_reply(line.as_bytes(), &out)?;
        }
    }

    #[test]
    fn random_frames_give_finite_twists(frames in prop::collection::vec(near_frames(), 1..10)) {
        let mut s = session();
        for line in frames {
            let mut out = Vec::new();
            s.handle_line(line.as_bytes(), &mut out);
            check_reply(line.as_bytes(), &out)?;
            prop_assert!(s.has_session());
        }
    }
}
