//! `--demo`: the plan as a table a person can read.

use clearway_proto::{PlanMsg, PlanOutcome};

/// A unit enum's name on the wire ("full", "unreachable"), as the messages spell it.
fn wire_name<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_value(value).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default()
}

/// The plan as text: a header line and one row per step (arm, approach angle in degrees, p,
/// placement).
pub fn plan_table(plan: &PlanMsg) -> String {
    let mut out = format!(
        "plan {} for target {} (world revision {}, checks {}, arms {})\n",
        plan.plan_id,
        plan.target,
        plan.world_revision,
        wire_name(&plan.checks),
        plan.arms.iter().map(|a| a.as_str()).collect::<Vec<_>>().join("+"),
    );
    if !plan.alternatives.is_empty() {
        out.push_str(&format!("other matches: {}\n", plan.alternatives.join(", ")));
    }
    if plan.status == PlanOutcome::Infeasible {
        let reason = plan.reason.as_ref().map(|r| format!("{}: {}", wire_name(&r.code), r.message)).unwrap_or_default();
        out.push_str(&format!("infeasible: {reason}\n"));
        return out;
    }
    out.push_str(&format!(
        "{:>4}  {:<7} {:<8} {:<6} {:>6} {:>9} {:>10}  {}\n",
        "step", "action", "object", "arm", "sector", "phi/deg", "p", "place [x, y] m"
    ));
    for (i, s) in plan.steps.iter().enumerate() {
        let action = s.action.as_str();
        let place = s.place.map(|p| format!("[{:.3}, {:.3}]", p[0], p[1])).unwrap_or_else(|| "-".to_owned());
        out.push_str(&format!(
            "{:>4}  {:<7} {:<8} {:<6} {:>6} {:>9.1} {:>10.6}  {}\n",
            i,
            action,
            s.object,
            s.arm.as_str(),
            s.sector,
            s.phi.to_degrees(),
            s.p,
            place
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use clearway_proto::{ArmName, ChecksMode, DiagnosticsMsg, StepAction, StepMsg};

    #[test]
    fn rows_show_degrees_p_and_placement() {
        let step = |action, object: &str, sector, phi, p, place| StepMsg {
            action,
            object: object.into(),
            arm: ArmName::Right,
            sector,
            phi,
            p,
            place,
            waypoints: vec![],
        };
        let plan = PlanMsg {
            plan_id: "p-1".into(),
            world_revision: 4,
            status: PlanOutcome::Ok,
            reason: None,
            target: "T".into(),
            alternatives: vec![],
            arms: vec![ArmName::Right],
            checks: ChecksMode::Full,
            steps: vec![
                step(StepAction::Remove, "1", 9, 0.829, 0.0011, Some([0.4, -0.6])),
                step(StepAction::Grasp, "T", 10, 0.916, 0.0059, None),
            ],
            diagnostics: DiagnosticsMsg::default(),
        };
        let table = plan_table(&plan);
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines.len(), 4, "{table}");
        assert_eq!(lines[0], "plan p-1 for target T (world revision 4, checks full, arms right)");
        assert!(lines[2].contains("remove") && lines[2].contains("47.5") && lines[2].contains("0.001100") && lines[2].contains("[0.400, -0.600]"), "{}", lines[2]);
        assert!(lines[3].contains("grasp") && lines[3].contains("52.5") && lines[3].trim_end().ends_with('-'), "{}", lines[3]);
        // An infeasible plan says why, in the wire's words.
        let reason = clearway_proto::InfeasibleMsg { code: clearway_proto::InfeasibleCode::UnreachableTarget, message: "out of reach".into(), blockers: vec![] };
        let infeasible = PlanMsg { status: PlanOutcome::Infeasible, reason: Some(reason), steps: vec![], checks: ChecksMode::Heuristic, ..plan };
        assert_eq!(plan_table(&infeasible), "plan p-1 for target T (world revision 4, checks heuristic, arms right)\ninfeasible: unreachable_target: out of reach\n");
    }
}
