//! Collision checks of one arm moving from rest, split into the links that move and the
//! links that stand still.
//!
//! Every configuration the planner checks differs from the rest posture in one arm's joints
//! only: the idle arm rests and the torso holds its posture. The other links then stand
//! exactly where they stand at rest (the link poses are reused bit for bit), so
//! - their contacts with a scene are the same for every such configuration: a prepared scene
//!   memoises them per arm ([`FixedLinksMemo`]);
//! - their pairs with each other keep their distances at rest, measured once when the robot
//!   is built; while the margin stays below the smallest of them, none can collide.
//!
//! A query then checks the moving links against the scene and against every link, and adds
//! the memo. Its answer is the full check's, contact for contact; configurations that move
//! anything else, and margins that reach the fixed pairs' clearance, take the full check.

use std::borrow::Cow;
use std::sync::OnceLock;

use super::collision::{links_moved_by, CheckScope, CollisionPair, RobotCollisionModel};
use super::robot_model::{JointId, JointMotion, RobotModel};

/// How far below the fixed pairs' clearance the margin must stay for them to be skipped:
/// the clearance is measured with an iterative distance, good to far better than this.
const CLEARANCE_GUARD: f64 = 1e-6;

/// One arm's split of the checked pairs.
#[derive(Debug, Clone)]
pub(crate) struct ArmMotion {
    /// Per variable: whether it is one of the arm chain's. A configuration that differs from
    /// rest in these only moves the arm.
    in_arm: Vec<bool>,
    /// The joints whose child links move with the arm, in id order.
    pub(crate) joints: Vec<JointId>,
    /// Per link: whether it moves with the arm.
    pub(crate) moved_links: Vec<bool>,
    /// The moving links against the scene, and every robot pair with a moving link.
    pub(crate) moving: CheckScope,
    /// The moving links against the scene only.
    pub(crate) moving_env: CheckScope,
    /// The other links against the scene.
    pub(crate) fixed_env: CheckScope,
    /// The smallest distance at rest between two links that do not move with the arm.
    fixed_clearance: f64,
}

impl ArmMotion {
    /// The split for the arm whose chain drives `variables`, with the robot at rest at
    /// `rest_poses`.
    pub(crate) fn new(model: &RobotModel, collision: &RobotCollisionModel, variables: &[usize], rest_poses: &[nalgebra::Isometry3<f64>]) -> Self {
        let joints: Vec<JointId> = model
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| match j.motion {
                JointMotion::Fixed => false,
                JointMotion::Variable(v) | JointMotion::Mimic { variable: v, .. } => variables.contains(&v),
            })
            .map(|(id, _)| id)
            .collect();
        let (moving_env, fixed_env) = collision.environment_scopes_split(model, &joints);
        let in_arm = (0..model.variables.len()).map(|v| variables.contains(&v)).collect();
        let moved_links = links_moved_by(model, &joints);
        Self {
            in_arm,
            joints: (0..model.joints.len()).filter(|&j| moved_links[model.joints[j].child]).collect(),
            moved_links,
            moving: collision.scope_moving(model, &joints),
            moving_env,
            fixed_env,
            fixed_clearance: collision.fixed_pair_clearance(model, &joints, rest_poses),
        }
    }

    /// Whether `q` differs from `rest` (bit for bit) in this arm's variables only.
    pub(crate) fn moves_alone(&self, q: &[f64], rest: &[f64]) -> bool {
        q.len() == self.in_arm.len() && q.iter().zip(rest).zip(&self.in_arm).all(|((a, b), &arm)| arm || a.to_bits() == b.to_bits())
    }

    /// Whether the fixed pairs may be skipped at `margin`.
    pub(crate) fn covers_margin(&self, margin: f64) -> bool {
        margin < self.fixed_clearance - CLEARANCE_GUARD
    }
}

/// What one prepared scene remembers of the fixed links, per arm, for the one margin it was
/// first asked with (other margins are computed afresh). Filled on first use: a memo of a
/// pure function, so answers do not depend on the order of queries.
#[derive(Debug, Clone, Default)]
pub struct FixedLinksMemo {
    contacts: [OnceLock<(u64, Vec<CollisionPair>)>; 2],
    touching: [OnceLock<(u64, bool)>; 2],
}

impl FixedLinksMemo {
    /// The fixed links' pairs within `margin` when arm `slot` moves, from `compute` on first
    /// use; borrowed from the memo when it holds them.
    pub(crate) fn contacts(&self, slot: usize, margin: f64, compute: impl FnOnce() -> Vec<CollisionPair>) -> Cow<'_, [CollisionPair]> {
        let key = margin.to_bits();
        if let Some((k, pairs)) = self.contacts[slot].get() {
            if *k == key {
                return Cow::Borrowed(pairs);
            }
        }
        // Only the first margin is kept; a second one finds the cell taken and is not stored.
        match self.contacts[slot].set((key, compute())) {
            Ok(()) => Cow::Borrowed(&self.contacts[slot].get().expect("just set").1),
            Err((_, pairs)) => Cow::Owned(pairs),
        }
    }

    /// Whether a fixed link comes within `margin` of the scene when arm `slot` moves.
    pub(crate) fn touching(&self, slot: usize, margin: f64, compute: impl FnOnce() -> bool) -> bool {
        let key = margin.to_bits();
        if let Some((k, touching)) = self.touching[slot].get() {
            if *k == key {
                return *touching;
            }
        }
        let touching = compute();
        let _ = self.touching[slot].set((key, touching));
        touching
    }
}
