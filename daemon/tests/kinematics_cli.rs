//! `clearwayd kinematics` end to end: one answer line per request, errors as lines, the tool
//! reading on after a bad line, and the start-up errors.

use std::io::Write;
use std::process::{Command, Stdio};

use serde_json::Value;

fn run(args: &[&str], input: &str) -> (bool, Vec<Value>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_clearwayd"))
        .arg("kinematics")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    let lines = String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    (out.status.success(), lines, String::from_utf8(out.stderr).unwrap())
}

#[test]
fn answers_every_line_and_survives_bad_ones() {
    let input = [
        r#"{"op":"info","id":1}"#,
        r#"not json"#,
        r#"{"op":"fk","q":{"right_arm_joint2":0.5}}"#,
        r#"{"op":"fk","q":{"no_such_joint":0.5}}"#,
        r#"{"op":"ik","chain":"middle","target":{"position":[0.5,-0.3,0.1],"quaternion":[0,0,0,1]}}"#,
        r#"{"op":"ik","chain":"right","target":{"position":[0.5,-0.3,0.1],"quaternion":[0,0,0,0]}}"#,
        r#"{"op":"ik","chain":"right","target":{"position":[3.0,-0.3,0.1],"quaternion":[0,0,0,1]},"rng_seed":3}"#,
        r#"{"op":"fly"}"#,
    ]
    .join("\n");
    let (ok, lines, _) = run(&[], &input);
    assert!(ok);
    assert_eq!(lines.len(), 8);
    assert_eq!(lines[0]["ok"], true);
    assert_eq!(lines[0]["id"], 1);
    assert_eq!(lines[0]["chains"]["right"]["tip"], "right_tcp");
    assert_eq!(lines[0]["variables"].as_array().unwrap().len(), 17);
    assert_eq!(lines[1]["ok"], false);
    assert_eq!(lines[2]["ok"], true);
    let shoulder = &lines[2]["links"]["right_arm_link1"]["position"];
    assert!((shoulder[2].as_f64().unwrap() - 0.4839).abs() < 1e-12, "{shoulder}");
    assert_eq!(lines[3]["ok"], false);
    assert!(lines[3]["error"].as_str().unwrap().contains("no_such_joint"));
    assert!(lines[4]["error"].as_str().unwrap().contains("unknown chain"), "{}", lines[4]);
    assert_eq!(lines[5]["ok"], false);
    assert_eq!(lines[6]["ok"], true);
    assert_eq!(lines[6]["solved"], false);
    assert!(lines[6]["position_error"].as_f64().unwrap() > 1.0);
    assert_eq!(lines[7]["ok"], false);
}

#[test]
fn ik_round_trip_through_the_tool() {
    let (_, fk, _) = run(&[], r#"{"op":"fk","q":{"left_arm_joint2":0.4,"left_arm_joint4":1.0,"left_arm_joint6":0.3}}"#);
    let tcp = &fk[0]["links"]["left_tcp"];
    let request = format!(
        r#"{{"op":"ik","chain":"left","target":{{"position":{},"quaternion":{}}},"seed":{{"left_arm_joint4":0.5}},"rng_seed":1}}"#,
        tcp["position"], tcp["quaternion"]
    );
    let (_, ik, _) = run(&[], &request);
    assert_eq!(ik[0]["solved"], true, "{}", ik[0]);
    assert!(ik[0]["position_error"].as_f64().unwrap() < 1e-4);
    assert!(ik[0]["time_us"].as_f64().unwrap() > 0.0);
    assert_eq!(ik[0]["q"]["right_arm_joint1"], 0.0);
}

#[test]
fn start_up_errors_are_reported() {
    let (ok, _, err) = run(&["--urdf", "/nonexistent/robot.urdf", "--base", "a", "--tip", "b"], "");
    assert!(!ok && err.contains("cannot read URDF"), "{err}");
    let dir = std::env::temp_dir().join(format!("clearway-kin-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("robot.urdf");
    std::fs::write(&urdf, clearway::defaults::JUSTIN_URDF).unwrap();
    let path = urdf.to_str().unwrap();
    let (ok, _, err) = run(&["--urdf", path], "");
    assert!(!ok && err.contains("--base"), "{err}");
    let (ok, _, err) = run(&["--urdf", path, "--base", "world", "--tip", "hand"], "");
    assert!(!ok && err.contains("unknown link"), "{err}");
    let (ok, lines, _) = run(&["--urdf", path, "--base", "world", "--tip", "right_tcp", "--free-torso"], r#"{"op":"info"}"#);
    assert!(ok);
    assert_eq!(lines[0]["chains"]["main"]["variables"].as_array().unwrap().len(), 10);
    std::fs::write(&urdf, "<robot name='x'><link name='a'>").unwrap();
    let (ok, _, err) = run(&["--urdf", path, "--base", "a", "--tip", "a"], "");
    assert!(!ok && err.contains("malformed URDF"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
