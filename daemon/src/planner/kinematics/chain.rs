//! A serial chain of a robot model from a base link to a tip link: forward kinematics of the
//! tip and the geometric Jacobian, both cheap enough to run inside an IK loop.
//!
//! At construction the path is compiled: runs of fixed joints are folded into the constant
//! transform in front of the next movable joint, every movable joint keeps its unit axis and
//! the source of its value (a chain column, or a locked value read from the configuration),
//! and the fixed tail after the last movable joint becomes one transform. Evaluating the chain
//! is then one pass over the movable joints with no allocation.

use nalgebra::{Isometry3, Matrix6xX, Translation3, Vector3, Vector6};

use super::KinematicsError;
use crate::planner::robot_model::{rotated_axis, then_about, JointKind, JointMotion, RobotModel};

/// How a movable joint on the chain moves.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Motion {
    Revolute,
    Prismatic,
}

/// One movable joint of a compiled chain.
#[derive(Debug, Clone, PartialEq)]
struct ChainJoint {
    /// Constant transform from the previous movable joint's frame (after its motion) to this
    /// joint's frame (before its motion): the fixed joints in between and this joint's origin.
    pre: Isometry3<f64>,
    /// Whether `pre` moves the origin: most joints of an arm sit where the previous one's
    /// frame is, and composing with them needs no rotated shift (see [`Chain::frame_of`]).
    shifts: bool,
    /// Unit axis in the joint frame.
    axis: Vector3<f64>,
    motion: Motion,
    /// Robot variable the value comes from.
    variable: usize,
    /// Value = multiplier * q[variable] + offset.
    multiplier: f64,
    offset: f64,
    /// The chain column this joint contributes to, when its variable is free in the chain.
    column: Option<usize>,
}

/// One movable joint's axis line in the base frame, at some configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAxis {
    /// A point on the axis: the joint frame's origin.
    pub point: Vector3<f64>,
    /// The unit axis direction.
    pub direction: Vector3<f64>,
    /// Whether the joint rotates (else it slides).
    pub revolute: bool,
    /// The chain column it drives, none when its variable is locked.
    pub column: Option<usize>,
    /// Joint value = multiplier * variable + offset.
    pub multiplier: f64,
    /// See `multiplier`.
    pub offset: f64,
}

/// A serial chain from `base` down to `tip`, with the variables IK may move.
///
/// Poses and Jacobians are expressed in the base link's frame (the world for Justin's arms).
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    base_name: String,
    tip_name: String,
    joint_names: Vec<String>,
    variable_count: usize,
    joints: Vec<ChainJoint>,
    /// Whether every chain variable drives exactly one joint (no mimic joint shares one):
    /// then each Jacobian column is written once instead of summed from zero.
    one_joint_per_column: bool,
    tail: Isometry3<f64>,
    variables: Vec<usize>,
    variable_names: Vec<String>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

/// Per-call working memory of a chain: one Jacobian column per chain variable, and the
/// leading locked joints folded into one transform.
///
/// Keeping it outside the chain lets a chain be shared immutably while each caller (an IK
/// solve) allocates its scratch once and reuses it for every iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainScratch {
    /// The Jacobian columns of the last [`Chain::pose_and_jacobian_into`] call.
    pub columns: Vec<Vector6<f64>>,
    /// The product of the joints before `start`.
    prefix: Isometry3<f64>,
    /// The first joint evaluated per call.
    start: usize,
}

impl Chain {
    /// Compiles the chain from `base` down to `tip` in `model`. `locked` names robot variables
    /// on the path that stay at their value in the configuration (the torso, usually); every
    /// other variable driving a joint on the path (directly or through a mimic joint) is a
    /// chain variable, in path order.
    pub fn new<S: AsRef<str>>(model: &RobotModel, base: &str, tip: &str, locked: &[S]) -> Result<Self, KinematicsError> {
        let base_id =
            model.link_id(base).ok_or_else(|| KinematicsError::UnknownLink { link: base.to_owned(), role: "base" })?;
        let tip_id =
            model.link_id(tip).ok_or_else(|| KinematicsError::UnknownLink { link: tip.to_owned(), role: "tip" })?;
        let mut locked_ids = Vec::with_capacity(locked.len());
        for name in locked {
            let id = model
                .variable_id(name.as_ref())
                .ok_or_else(|| KinematicsError::UnknownJoint { joint: name.as_ref().to_owned() })?;
            locked_ids.push(id);
        }
        let path = model
            .path_down(base_id, tip_id)
            .ok_or_else(|| KinematicsError::TipNotBelowBase { base: base.to_owned(), tip: tip.to_owned() })?;

        let mut joints = Vec::new();
        let mut joint_names = Vec::new();
        let mut variables: Vec<usize> = Vec::new();
        let mut pending = Isometry3::identity();
        for &link in &path[1..] {
            let joint_id = model.links[link].parent_joint.expect("a link below the base has a parent joint");
            let joint = &model.joints[joint_id];
            let (variable, multiplier, offset) = match joint.motion {
                JointMotion::Fixed => {
                    pending *= joint.origin;
                    continue;
                }
                JointMotion::Variable(v) => (v, 1.0, 0.0),
                JointMotion::Mimic { variable, multiplier, offset } => (variable, multiplier, offset),
            };
            let motion = match joint.kind {
                JointKind::Prismatic => Motion::Prismatic,
                JointKind::Revolute | JointKind::Continuous => Motion::Revolute,
                JointKind::Fixed => unreachable!("fixed joints have JointMotion::Fixed"),
            };
            let column = if locked_ids.contains(&variable) {
                None
            } else if let Some(c) = variables.iter().position(|&v| v == variable) {
                Some(c)
            } else {
                variables.push(variable);
                Some(variables.len() - 1)
            };
            let pre = pending * joint.origin;
            joints.push(ChainJoint {
                pre,
                shifts: pre.translation.vector != Vector3::zeros(),
                axis: joint.axis.into_inner(),
                motion,
                variable,
                multiplier,
                offset,
                column,
            });
            joint_names.push(joint.name.clone());
            pending = Isometry3::identity();
        }
        if variables.is_empty() {
            return Err(KinematicsError::NoVariables { base: base.to_owned(), tip: tip.to_owned() });
        }
        let one_joint_per_column =
            (0..variables.len()).all(|c| joints.iter().filter(|j: &&ChainJoint| j.column == Some(c)).count() == 1);
        let variable_names = variables.iter().map(|&v| model.variables[v].name.clone()).collect();
        let lower = variables.iter().map(|&v| model.variables[v].limits[0]).collect();
        let upper = variables.iter().map(|&v| model.variables[v].limits[1]).collect();
        Ok(Self {
            base_name: base.to_owned(),
            tip_name: tip.to_owned(),
            joint_names,
            variable_count: model.variables.len(),
            joints,
            one_joint_per_column,
            tail: pending,
            variables,
            variable_names,
            lower,
            upper,
        })
    }

    /// The base link's name.
    pub fn base(&self) -> &str {
        &self.base_name
    }

    /// The tip link's name.
    pub fn tip(&self) -> &str {
        &self.tip_name
    }

    /// The chain's variables as indices into the full-robot configuration, in path order.
    pub fn variables(&self) -> &[usize] {
        &self.variables
    }

    /// The names of the chain's variables, in the order of [`Chain::variables`].
    pub fn variable_names(&self) -> &[String] {
        &self.variable_names
    }

    /// The movable joints on the path (free, mimic and locked), base first.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Lower limits of the chain variables.
    pub fn lower_limits(&self) -> &[f64] {
        &self.lower
    }

    /// Upper limits of the chain variables.
    pub fn upper_limits(&self) -> &[f64] {
        &self.upper
    }

    /// Number of variables of the whole robot (the length of every configuration).
    pub fn robot_variable_count(&self) -> usize {
        self.variable_count
    }

    /// Checks that `q_full` is a full-robot configuration for this chain's robot.
    pub fn check_configuration(&self, q_full: &[f64]) -> Result<(), KinematicsError> {
        if q_full.len() == self.variable_count {
            Ok(())
        } else {
            Err(KinematicsError::ConfigurationLength { got: q_full.len(), expected: self.variable_count })
        }
    }

    /// A scratch sized for this chain, for [`Chain::pose_and_jacobian_into`].
    pub fn scratch(&self) -> ChainScratch {
        ChainScratch { columns: vec![Vector6::zeros(); self.variables.len()], prefix: Isometry3::identity(), start: 0 }
    }

    /// A scratch that folds the locked joints in front of the first chain variable at their
    /// values in `q_full` (the torso under an arm), so that every later call skips them.
    /// Valid for configurations with those values, which IK never changes.
    pub fn scratch_at(&self, q_full: &[f64]) -> ChainScratch {
        let mut scratch = self.scratch();
        for joint in &self.joints {
            if joint.column.is_some() {
                break;
            }
            scratch.prefix = Self::advance(&scratch.prefix, joint, q_full);
            scratch.start += 1;
        }
        scratch
    }

    /// [`Chain::tip_pose`] with the locked prefix of `scratch` (see [`Chain::scratch_at`]).
    pub fn tip_pose_in(&self, q_full: &[f64], scratch: &ChainScratch) -> Isometry3<f64> {
        let mut pose = scratch.prefix;
        for joint in &self.joints[scratch.start..] {
            pose = Self::advance(&pose, joint, q_full);
        }
        pose * self.tail
    }

    /// The pose after `joint` from the pose before it. Every pose of the chain is composed
    /// this one way, so tip poses agree bit for bit whichever function computes them.
    #[inline(always)]
    fn advance(pose: &Isometry3<f64>, joint: &ChainJoint, q_full: &[f64]) -> Isometry3<f64> {
        Self::move_frame(&Self::frame_of(pose, joint), joint, q_full)
    }

    /// `pose * joint.pre`, the joint's frame before its motion. When `pre` does not move the
    /// origin the rotated shift is a zero vector and adding it changes no value, so it is
    /// left out (only the sign of a zero coordinate could differ).
    #[inline(always)]
    fn frame_of(pose: &Isometry3<f64>, joint: &ChainJoint) -> Isometry3<f64> {
        if joint.shifts {
            pose * joint.pre
        } else {
            Isometry3::from_parts(pose.translation, pose.rotation * joint.pre.rotation)
        }
    }

    /// The joint's motion applied to its frame (the pose before it times its fixed `pre`):
    /// a rotation about, or a translation along, its axis.
    #[inline(always)]
    fn move_frame(frame: &Isometry3<f64>, joint: &ChainJoint, q_full: &[f64]) -> Isometry3<f64> {
        let value = joint.multiplier * q_full[joint.variable] + joint.offset;
        match joint.motion {
            Motion::Revolute => Isometry3::from_parts(frame.translation, then_about(&frame.rotation, &joint.axis, value)),
            Motion::Prismatic => frame * Translation3::from(joint.axis * value),
        }
    }

    /// Pose of the tip in the base frame for the full-robot configuration `q_full`.
    ///
    /// Panics when `q_full` is shorter than the robot's variable count (see
    /// [`Chain::check_configuration`] for a checked entry).
    pub fn tip_pose(&self, q_full: &[f64]) -> Isometry3<f64> {
        let mut pose = Isometry3::identity();
        for joint in &self.joints {
            pose = Self::advance(&pose, joint, q_full);
        }
        pose * self.tail
    }

    /// Every movable joint's axis line (base frame) at `q_full`, base first: what
    /// closed-form solvers read the chain's geometry from.
    pub fn joint_axes(&self, q_full: &[f64]) -> Vec<JointAxis> {
        let mut pose = Isometry3::identity();
        let mut axes = Vec::with_capacity(self.joints.len());
        for joint in &self.joints {
            let frame = Self::frame_of(&pose, joint);
            axes.push(JointAxis {
                point: frame.translation.vector,
                direction: rotated_axis(&frame.rotation, &joint.axis),
                revolute: joint.motion == Motion::Revolute,
                column: joint.column,
                multiplier: joint.multiplier,
                offset: joint.offset,
            });
            pose = Self::move_frame(&frame, joint, q_full);
        }
        axes
    }

    /// The tip pose and the geometric Jacobian (base frame, linear rows then angular rows,
    /// at the tip) as a newly allocated 6 x n matrix, n = [`Chain::variables`]`.len()`.
    pub fn jacobian(&self, q_full: &[f64]) -> (Isometry3<f64>, Matrix6xX<f64>) {
        let mut scratch = self.scratch();
        let pose = self.pose_and_jacobian_into(q_full, &mut scratch);
        (pose, Matrix6xX::from_columns(&scratch.columns))
    }

    /// The tip pose, writing the Jacobian columns into `scratch` (no allocation). A scratch
    /// from [`Chain::scratch_at`] must come from a configuration with the same locked prefix.
    ///
    /// Column c is d(tip twist)/d(q\[variables\[c\]\]): the sum over the joints driven by that
    /// variable of multiplier * (axis x (p_tip - p_joint), axis) for a revolute joint and
    /// multiplier * (axis, 0) for a prismatic one.
    pub fn pose_and_jacobian_into(&self, q_full: &[f64], scratch: &mut ChainScratch) -> Isometry3<f64> {
        let columns = &mut scratch.columns;
        let single = self.one_joint_per_column;
        if !single {
            for c in columns.iter_mut() {
                *c = Vector6::zeros();
            }
        }
        let mut pose = scratch.prefix;
        for joint in &self.joints[scratch.start..] {
            // The joint frame before its motion: the axis and origin do not depend on the value.
            let frame = Self::frame_of(&pose, joint);
            if let Some(col) = joint.column {
                let mut axis = rotated_axis(&frame.rotation, &joint.axis);
                // Most joints are driven 1:1; multiplying by 1 changes nothing.
                if joint.multiplier != 1.0 {
                    axis *= joint.multiplier;
                }
                let column = &mut columns[col];
                match joint.motion {
                    // Written, not added to zero: the same values (up to the sign of a zero).
                    Motion::Revolute if single => {
                        let lin = -axis.cross(&frame.translation.vector);
                        *column = Vector6::new(lin.x, lin.y, lin.z, axis.x, axis.y, axis.z);
                    }
                    Motion::Prismatic if single => *column = Vector6::new(axis.x, axis.y, axis.z, 0.0, 0.0, 0.0),
                    Motion::Revolute => {
                        // Linear part finished below: axis x p_tip - axis x p_joint.
                        let lin = -axis.cross(&frame.translation.vector);
                        column[0] += lin.x;
                        column[1] += lin.y;
                        column[2] += lin.z;
                        column[3] += axis.x;
                        column[4] += axis.y;
                        column[5] += axis.z;
                    }
                    Motion::Prismatic => {
                        column[0] += axis.x;
                        column[1] += axis.y;
                        column[2] += axis.z;
                    }
                }
            }
            pose = Self::move_frame(&frame, joint, q_full);
        }
        let tip = pose * self.tail;
        let p = tip.translation.vector;
        for column in columns.iter_mut() {
            let w = Vector3::new(column[3], column[4], column[5]);
            let add = w.cross(&p);
            column[0] += add.x;
            column[1] += add.y;
            column[2] += add.z;
        }
        tip
    }
}

