//! Conversions between the wire messages of `clearway-proto` and the planner's domain types.
//!
//! This is the one boundary where wire types meet the planner: the planner never sees a
//! message, and a message never carries a domain type.

use std::collections::BTreeMap;

use clearway_proto::{
    ArmName, ChecksMode, DiagnosticsMsg, ExplainReply, HistogramMsg, InfeasibleCode as InfeasibleCodeMsg, InfeasibleMsg, ObjectMsg,
    PlanMsg, PlanOutcome, PoseMsg, ReachSampleMsg, ReachabilityMsg, RemovalMsg, RemovalTreeMsg, SceneMsg, ShapeMsg, StepAction as StepActionMsg,
    StepMsg, StretchMsg, TableMsg, TreeEdgeMsg, TreeNodeMsg, WaypointMsg, WaypointName,
};
use nalgebra::Isometry3;

use crate::planner::arm::Arm;
use crate::planner::plan::{
    Checks, Explanation, HistogramReport, Infeasibility, InfeasibleCode, Plan, Reachability, RemovalTree, StepAction, WaypointKind,
};
use crate::planner::world::{Object, Shape, Table, World, WorldError};

/// The planner's arm for a wire arm name.
pub fn arm_from_msg(arm: ArmName) -> Arm {
    match arm {
        ArmName::Right => Arm::Right,
        ArmName::Left => Arm::Left,
    }
}

/// The wire name of an arm.
pub fn arm_to_msg(arm: Arm) -> ArmName {
    match arm {
        Arm::Right => ArmName::Right,
        Arm::Left => ArmName::Left,
    }
}

/// The planner's checks for a wire checks mode.
pub fn checks_from_msg(checks: ChecksMode) -> Checks {
    match checks {
        ChecksMode::Heuristic => Checks::Heuristic,
        ChecksMode::Full => Checks::Full,
    }
}

/// The wire checks mode.
pub fn checks_to_msg(checks: Checks) -> ChecksMode {
    match checks {
        Checks::Heuristic => ChecksMode::Heuristic,
        Checks::Full => ChecksMode::Full,
    }
}

/// The planner's table for a wire table (validated when the world is built).
pub fn table_from_msg(table: &TableMsg) -> Table {
    Table { x: table.x, y: table.y, thickness: table.thickness }
}

/// The wire table.
pub fn table_to_msg(table: &Table) -> TableMsg {
    TableMsg { x: table.x, y: table.y, thickness: table.thickness }
}

/// The planner's object for a wire object (validated when the world is built, or with
/// [`Object::validate`]).
pub fn object_from_msg(msg: &ObjectMsg) -> Object {
    let shape = match msg.shape {
        ShapeMsg::Cylinder { radius, height } => Shape::Cylinder { radius, height },
        ShapeMsg::Box { size, yaw } => Shape::Box { size, yaw },
    };
    Object {
        id: msg.id.clone(),
        label: msg.label.clone(),
        attributes: msg.attributes.clone(),
        movable: msg.movable,
        position: msg.position,
        shape,
    }
}

/// The wire object.
pub fn object_to_msg(object: &Object) -> ObjectMsg {
    let shape = match object.shape {
        Shape::Cylinder { radius, height } => ShapeMsg::Cylinder { radius, height },
        Shape::Box { size, yaw } => ShapeMsg::Box { size, yaw },
    };
    ObjectMsg {
        id: object.id.clone(),
        label: object.label.clone(),
        attributes: object.attributes.clone(),
        movable: object.movable,
        position: object.position,
        shape,
        stamp: None,
    }
}

/// A validated world from a scene; the scene's table when it has one, `default_table`
/// otherwise.
pub fn world_from_scene(scene: &SceneMsg, default_table: &Table) -> Result<World, WorldError> {
    let table = scene.table.as_ref().map(table_from_msg).unwrap_or(*default_table);
    World::new(table, scene.objects.iter().map(object_from_msg).collect())
}

/// A pose as position and [x, y, z, w] quaternion.
pub fn pose_to_msg(pose: &Isometry3<f64>) -> PoseMsg {
    let t = pose.translation.vector;
    let q = pose.rotation.coords;
    PoseMsg { position: [t.x, t.y, t.z], quaternion: [q.x, q.y, q.z, q.w] }
}

fn waypoint_name(kind: WaypointKind) -> WaypointName {
    match kind {
        WaypointKind::Pregrasp => WaypointName::Pregrasp,
        WaypointKind::Grasp => WaypointName::Grasp,
        WaypointKind::Lift => WaypointName::Lift,
        WaypointKind::PlaceAbove => WaypointName::PlaceAbove,
        WaypointKind::Place => WaypointName::Place,
        WaypointKind::Retreat => WaypointName::Retreat,
    }
}

fn infeasible_to_msg(i: &Infeasibility) -> InfeasibleMsg {
    let code = match i.code {
        InfeasibleCode::UnmovableBlocker => InfeasibleCodeMsg::UnmovableBlocker,
        InfeasibleCode::UnreachableTarget => InfeasibleCodeMsg::UnreachableTarget,
        InfeasibleCode::BudgetSpent => InfeasibleCodeMsg::BudgetSpent,
    };
    InfeasibleMsg { code, message: i.message.clone(), blockers: i.blockers.clone() }
}

fn histogram_to_msg(h: &HistogramReport) -> HistogramMsg {
    HistogramMsg {
        object: h.object.clone(),
        arm: arm_to_msg(h.arm),
        removed: h.removed.clone(),
        phi: h.phi.clone(),
        p: h.p.clone(),
        open: h.open.clone(),
        ik: h.ik.clone(),
        collision_free: h.collision_free.clone(),
        threshold: h.threshold,
    }
}

fn tree_to_msg(tree: &RemovalTree) -> RemovalTreeMsg {
    RemovalTreeMsg {
        nodes: tree
            .nodes
            .iter()
            .map(|n| TreeNodeMsg {
                id: n.id,
                parent: n.parent,
                depth: n.depth,
                removed: n.removed.clone(),
                removal: n.removal.as_ref().map(|r| RemovalMsg {
                    object: r.object.clone(),
                    arm: arm_to_msg(r.arm),
                    sector: r.sector,
                    p: r.p,
                    place: r.place,
                }),
                leaf: n.leaf,
                target_p: n.target_p,
            })
            .collect(),
        edges: tree
            .nodes
            .iter()
            .filter_map(|n| {
                let parent = n.parent?;
                let object = n.removal.as_ref()?.object.clone();
                Some(TreeEdgeMsg { from: parent, to: n.id, object })
            })
            .collect(),
        leaves: tree.leaves.clone(),
        chosen_leaf: tree.chosen_leaf,
        budget_spent: tree.budget_spent,
    }
}

fn reachability_to_msg(r: &Reachability) -> ReachabilityMsg {
    ReachabilityMsg {
        arm: arm_to_msg(r.arm),
        step: r.step,
        samples: r.samples.iter().map(|s| ReachSampleMsg { angle: s.angle, ik: s.ik, collision_free: s.collision_free }).collect(),
        largest_stretch: r.largest_stretch.map(|s| StretchMsg { start: s.start, end: s.end, count: s.count }),
    }
}

/// The wire plan for a domain plan. With heuristic checks the waypoints carry no joints (no
/// IK was solved); otherwise every waypoint names every configuration variable.
pub fn plan_to_msg(plan: &Plan, plan_id: &str, world_revision: u64) -> PlanMsg {
    let steps = match plan.infeasible {
        Some(_) => Vec::new(),
        None => plan
            .steps
            .iter()
            .map(|s| StepMsg {
                action: match s.action {
                    StepAction::Remove => StepActionMsg::Remove,
                    StepAction::Grasp => StepActionMsg::Grasp,
                },
                object: s.object.clone(),
                arm: arm_to_msg(s.arm),
                sector: s.sector,
                phi: s.phi,
                p: s.p,
                place: s.place,
                waypoints: s
                    .waypoints
                    .iter()
                    .map(|w| WaypointMsg {
                        name: waypoint_name(w.kind),
                        tcp: pose_to_msg(&w.tcp),
                        joints: match &w.joints {
                            Some(q) => plan.variable_names.iter().cloned().zip(q.iter().copied()).collect(),
                            None => BTreeMap::new(),
                        },
                    })
                    .collect(),
            })
            .collect(),
    };
    PlanMsg {
        plan_id: plan_id.to_owned(),
        world_revision,
        status: if plan.infeasible.is_some() { PlanOutcome::Infeasible } else { PlanOutcome::Ok },
        reason: plan.infeasible.as_ref().map(infeasible_to_msg),
        target: plan.target.clone(),
        alternatives: Vec::new(),
        arms: plan.arms.iter().map(|&a| arm_to_msg(a)).collect(),
        checks: checks_to_msg(plan.checks),
        steps,
        diagnostics: DiagnosticsMsg { tree: tree_to_msg(&plan.tree), histograms: plan.histograms.iter().map(histogram_to_msg).collect() },
    }
}

/// The wire reply for an explanation.
pub fn explanation_to_msg(explanation: &Explanation, world_revision: u64) -> ExplainReply {
    ExplainReply {
        object: explanation.object.clone(),
        world_revision,
        histograms: explanation.histograms.iter().map(histogram_to_msg).collect(),
        reachability: explanation.reachability.iter().map(reachability_to_msg).collect(),
        tree: tree_to_msg(&explanation.tree),
        infeasible: explanation.infeasible.as_ref().map(infeasible_to_msg),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objects_round_trip() {
        let msg: ObjectMsg = serde_json::from_str(
            r#"{"id": "b", "label": "box", "position": [0.5, 0.1, 0.0], "shape": {"type": "box", "size": [0.1, 0.2, 0.3], "yaw": 0.4}}"#,
        )
        .unwrap();
        let o = object_from_msg(&msg);
        assert!(o.movable);
        assert_eq!(o.shape, Shape::Box { size: [0.1, 0.2, 0.3], yaw: 0.4 });
        assert_eq!(object_to_msg(&o), msg);
    }

    #[test]
    fn scenes_use_their_table_or_the_default() {
        let mut scene: SceneMsg = serde_json::from_str(
            r#"{"objects": [{"id": "a", "label": "cup", "position": [0.5, 0.0, 0.0], "shape": {"type": "cylinder", "radius": 0.03, "height": 0.1}}]}"#,
        )
        .unwrap();
        let w = world_from_scene(&scene, &Table::default()).unwrap();
        assert_eq!(*w.table(), Table::default());
        scene.table = Some(TableMsg { x: [0.6, 1.0], y: [-0.5, 0.5], thickness: 0.05 });
        assert!(matches!(world_from_scene(&scene, &Table::default()), Err(WorldError::OffTable { .. })));
    }
}
