//! `clearwayd collision` as a process: JSON lines in, one JSON line out per line, errors
//! answered without stopping.

use std::io::Write;
use std::process::{Command, Stdio};

use serde_json::Value;

const ROBOT: &str = r#"<robot name="pair">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="arm"><collision><origin xyz="0.5 0 0"/><geometry><sphere radius="0.1"/></geometry></collision></link>
  <joint name="yaw" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"#;

fn run(lines: &[&str]) -> Vec<Value> {
    let dir = std::env::temp_dir().join(format!("clearway-collision-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("pair.urdf");
    std::fs::write(&urdf, ROBOT).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_clearwayd"))
        .args(["collision", "--urdf", urdf.to_str().unwrap(), "--samples", "50"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    for l in lines {
        writeln!(stdin, "{l}").unwrap();
    }
    drop(stdin);
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

#[test]
fn info_check_distances_and_errors() {
    let cup = r#"{"id":"cup","label":"cup","position":[0.5,0.0,0.0],"shape":{"type":"cylinder","radius":0.05,"height":0.195}}"#;
    let check = format!(r#"{{"op":"check","q":{{"yaw":0.0}},"objects":[{cup}],"table":null}}"#);
    let check_turned = format!(r#"{{"op":"check","q":{{"yaw":1.5}},"objects":[{cup}],"table":null}}"#);
    let allowed = format!(r#"{{"op":"check","objects":[{cup}],"table":null,"allow":[["arm","cup"]]}}"#);
    let distances = format!(r#"{{"op":"distances","objects":[{cup}]}}"#);
    let out = run(&[
        r#"{"op":"info"}"#,
        &check,
        "this is not json",
        &check_turned,
        &allowed,
        r#"{"op":"check","q":{"nope":1.0}}"#,
        &distances,
        r#"{"op":"check","margin":-1}"#,
    ]);
    assert_eq!(out.len(), 8);
    assert_eq!(out[0]["links"], serde_json::json!(["base", "arm"]));
    assert_eq!(out[0]["self_pairs"], serde_json::json!([]));
    assert_eq!(out[0]["allowed"][0]["reason"], "adjacent");
    assert_eq!(out[0]["margin"], 0.01);
    // The sphere's bottom is at z = 0.2, the cup's top at 0.195: within the margin.
    assert_eq!(out[1]["free"], false);
    let pairs = out[1]["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 1, "{pairs:?}");
    assert_eq!((pairs[0]["a"].as_str(), pairs[0]["b"].as_str()), (Some("arm"), Some("cup")));
    assert!((pairs[0]["distance"].as_f64().unwrap() - 0.005).abs() < 1e-7);
    assert!(out[2]["error"].as_str().unwrap().contains("malformed"));
    assert_eq!(out[3]["free"], true);
    assert_eq!(out[4]["free"], true);
    assert!(out[5]["error"].as_str().unwrap().contains("nope"));
    let d = out[6]["pairs"].as_array().unwrap();
    let cup_d = d.iter().find(|p| p["a"] == "arm" && p["b"] == "cup").unwrap()["distance"].as_f64().unwrap();
    assert!((cup_d - 0.005).abs() < 1e-7);
    let table_d = d.iter().find(|p| p["a"] == "base" && p["b"] == "table").unwrap()["distance"].as_f64().unwrap();
    assert!(table_d > 0.0);
    assert!(out[7]["error"].as_str().unwrap().contains("margin"));
}

#[test]
fn print_matrix_lists_every_pair_with_its_verdict() {
    let dir = std::env::temp_dir().join(format!("clearway-collision-matrix-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("pair.urdf");
    std::fs::write(&urdf, ROBOT).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_clearwayd"))
        .args(["collision", "--urdf", urdf.to_str().unwrap(), "--samples", "10", "--print-matrix"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines, ["# link pairs: allowed (reason) or checked; 10 samples", "base arm adjacent"]);
}
