//! `clearwayd plan` end to end: the binary reads a fixture and prints a `PlanMsg`.

mod support;

use std::process::Command;

use clearway_proto::{ExplainReply, InfeasibleCode, PlanMsg, PlanOutcome};
use support::fixture_path as fixture;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_clearwayd")).arg("plan").args(args).output().unwrap()
}

#[test]
fn a_reader_that_stops_reading_ends_the_tool_quietly() {
    // `clearwayd plan ... | head -c 300`: the plan (over 100 kB) meets a closed pipe.
    let mut child = Command::new(env!("CARGO_BIN_EXE_clearwayd"))
        .args(["plan", "--scene", &fixture("clutter-20")])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut head = [0u8; 300];
    std::io::Read::read_exact(&mut stdout, &mut head).unwrap();
    drop(stdout);
    let out = child.wait_with_output().unwrap();
    assert!(head.starts_with(b"{"), "{}", String::from_utf8_lossy(&head));
    assert!(out.status.success(), "{:?}: {}", out.status, String::from_utf8_lossy(&out.stderr));
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn prints_the_heuristic_plan_of_a_fixture() {
    let out = run(&["--scene", &fixture("paper-exp1"), "--target", "T", "--arms", "right", "--checks", "heuristic"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let plan: PlanMsg = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan.status, PlanOutcome::Ok);
    assert_eq!(plan.plan_id, "");
    assert_eq!(plan.world_revision, 0);
    let order: Vec<&str> = plan.steps.iter().map(|s| s.object.as_str()).collect();
    assert_eq!(order, ["1", "2", "T"]);
    assert_eq!(plan.steps[0].place, Some([0.4, -0.6]));
    assert_eq!(plan.steps[0].waypoints.len(), 6);
    assert_eq!(plan.steps[2].waypoints.len(), 3);
}

#[test]
fn walled_is_infeasible_and_explain_reports_reachability() {
    let out = run(&["--scene", &fixture("walled")]);
    assert!(out.status.success());
    let plan: PlanMsg = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan.status, PlanOutcome::Infeasible);
    assert_eq!(plan.reason.unwrap().code, InfeasibleCode::UnmovableBlocker);
    let out = run(&["--scene", &fixture("free"), "--explain"]);
    assert!(out.status.success());
    let reply: ExplainReply = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(reply.reachability.len(), 2);
    assert_eq!(reply.reachability[0].samples.len(), 72);
    assert!(reply.infeasible.is_none());
}

#[test]
fn bad_input_fails_with_a_message() {
    let out = run(&["--scene", &fixture("free"), "--target", "nobody"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("nobody"));
    let out = run(&["--scene", "/nonexistent.json"]);
    assert!(!out.status.success());
}
