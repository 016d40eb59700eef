//! Which pairs a query checks: all of them, or only those that can change when some joints
//! moved (one arm's links against everything, the rest of the robot as a fixed obstacle).

use crate::planner::robot_model::{JointId, RobotModel};

/// The pairs one query checks, as slots of the robot's links with geometry.
///
/// Built by [`super::RobotCollisionModel::full_scope`] or
/// [`super::RobotCollisionModel::scope_moving`]; reuse it across queries.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CheckScope {
    /// Robot link pairs (slots, lower first) checked against each other.
    pub(crate) self_pairs: Vec<(usize, usize)>,
    /// Slots checked against every environment body.
    pub(crate) env_slots: Vec<usize>,
}

impl CheckScope {
    /// How many robot-versus-robot pairs the scope checks.
    pub fn self_pair_count(&self) -> usize {
        self.self_pairs.len()
    }

    /// How many links the scope checks against the environment.
    pub fn env_link_count(&self) -> usize {
        self.env_slots.len()
    }
}

/// The links that move when any of `joints` moves: every link below one of them.
pub fn links_moved_by(model: &RobotModel, joints: &[JointId]) -> Vec<bool> {
    let mut moved = vec![false; model.links.len()];
    // Joints are in topological order: a link moves when its parent joint is one of `joints`
    // or its parent link moves.
    for (id, joint) in model.joints.iter().enumerate() {
        if joints.contains(&id) || moved[joint.parent] {
            moved[joint.child] = true;
        }
    }
    moved
}

