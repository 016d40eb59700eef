//! The planning backend `clearwayd` runs: the planning core on the configured URDF robot.
//!
//! This is the one place where wire messages meet the planner: each call converts the world
//! snapshot with `convert`, runs the pure planner and converts its answer back.

use std::collections::BTreeMap;
use std::sync::Arc;

use clearway_proto::{
    ArmName, ErrorCode, ErrorMsg, ExplainReply, ExplainRequest, HeldMsg, HoldMsg, ObjectMsg, PlanMsg, SceneMsg, StepMsg, TableMsg, WorldMsg,
};
use thiserror::Error;

use super::backend::{PlanRequest, PlanningBackend, StopFlag};
use super::config::Config;
use crate::convert;
use crate::defaults::JUSTIN_URDF;
use crate::planner::feasibility::solve_grasp;
use crate::planner::grasp_frame::ObjectFrame;
use crate::planner::grasp_poses::grasp_poses;
use crate::planner::params::PlannerParams;
use crate::planner::plan::{PlanError, PlanRequest as CorePlanRequest};
use crate::planner::planning;
use crate::planner::urdf_robot::{UrdfRobot, UrdfRobotError};
use crate::planner::overlap::{overlap_with, MAX_OVERLAP};
use crate::planner::kinematics::KinematicsError;
use crate::planner::robot_oracle::RobotOracle;
use crate::planner::robot_spec::set_posture;
use crate::planner::world::{HeldObject, Table, World, WorldError};

/// Why the backend could not be built from the config.
#[derive(Debug, Error)]
pub enum BackendError {
    /// The configured URDF file could not be read.
    #[error("cannot read robot.urdf {path}: {source}")]
    ReadUrdf {
        /// The file.
        path: std::path::PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The URDF, the robot spec or the IK/collision parameters do not make a robot.
    #[error("robot {name:?}: {source}")]
    Robot {
        /// The robot's configured name.
        name: String,
        /// What was wrong.
        source: UrdfRobotError,
    },
}

/// The backend for `config`: the planning core on the configured robot.
pub fn default_backend(config: &Config) -> Result<Arc<dyn PlanningBackend>, BackendError> {
    Ok(Arc::new(PlannerBackend::new(config)?))
}

/// The planning core behind [`PlanningBackend`].
pub struct PlannerBackend {
    robot: UrdfRobot,
    params: PlannerParams,
    default_table: Table,
}

impl PlannerBackend {
    /// Loads the robot (the configured URDF file, or the embedded Justin URDF) and builds its
    /// kinematics and collision model.
    pub fn new(config: &Config) -> Result<Self, BackendError> {
        let urdf = match &config.robot.urdf {
            Some(path) => std::fs::read_to_string(path).map_err(|source| BackendError::ReadUrdf { path: path.clone(), source })?,
            None => JUSTIN_URDF.to_owned(),
        };
        let robot = UrdfRobot::new(&urdf, &config.robot.spec, config.ik.clone(), &config.collision)
            .map_err(|source| BackendError::Robot { name: config.robot.name.clone(), source })?;
        Ok(Self { robot, params: config.planner.clone(), default_table: Table::default() })
    }

    fn world(&self, world: &WorldMsg) -> Result<World, ErrorMsg> {
        let table = convert::table_from_msg(&world.table);
        let on_table = World::new(table, world.objects.iter().map(convert::object_from_msg).collect()).map_err(invalid)?;
        let held = world.held.iter().filter_map(|h| self.held_object(h).transpose()).collect::<Result<Vec<_>, _>>()?;
        on_table.holding(held).map_err(invalid)
    }

    /// The planner's view of a held object: where its hand holds it, the holding arm's
    /// posture read from the hold's joints (the robot's rest for joints it does not name);
    /// none without a hold, which leaves the arm at rest and the object out of the checks.
    fn held_object(&self, held: &HeldMsg) -> Result<Option<HeldObject>, ErrorMsg> {
        let Some(hold) = &held.hold else { return Ok(None) };
        let mut configuration = self.robot.rest_configuration();
        set_posture(self.robot.model(), &hold.joints, &mut configuration).map_err(|e| match e {
            KinematicsError::UnknownJoint { joint } => {
                invalid(format!("held object {:?}: the hold names joint {joint:?}, which is no joint of the robot", held.object.id))
            }
            other => invalid(other),
        })?;
        let mut object = convert::object_from_msg(&held.object);
        object.position = hold.position;
        Ok(Some(HeldObject { arm: convert::arm_from_msg(held.arm), object, configuration }))
    }
}

fn invalid(e: impl std::fmt::Display) -> ErrorMsg {
    ErrorMsg { code: ErrorCode::InvalidValue, message: e.to_string() }
}

fn plan_error(e: PlanError) -> ErrorMsg {
    let code = match e {
        PlanError::UnknownObject { .. } => ErrorCode::UnknownObject,
        PlanError::FixedTarget { .. } => ErrorCode::FixedTarget,
        PlanError::HandsFull { .. } => ErrorCode::HandOccupied,
        PlanError::NoArms | PlanError::Params(_) => ErrorCode::InvalidValue,
        PlanError::Stopped => ErrorCode::Cancelled,
        _ => ErrorCode::Internal,
    };
    ErrorMsg { code, message: e.to_string() }
}

fn arms(arms: &[ArmName]) -> Vec<crate::planner::arm::Arm> {
    arms.iter().copied().map(convert::arm_from_msg).collect()
}

impl PlanningBackend for PlannerBackend {
    fn validate_scene(&self, scene: &SceneMsg) -> Result<(), ErrorMsg> {
        convert::world_from_scene(scene, &self.default_table).map(|_| ()).map_err(invalid)
    }

    fn validate_world(&self, world: &WorldMsg) -> Result<(), ErrorMsg> {
        self.world(world).map(|_| ())
    }

    fn validate_object(&self, object: &ObjectMsg, table: &TableMsg, others: &mut dyn Iterator<Item = &ObjectMsg>) -> Result<(), ErrorMsg> {
        let object = convert::object_from_msg(object);
        object.validate(&convert::table_from_msg(table)).map_err(invalid)?;
        let others: Vec<_> = others.map(convert::object_from_msg).collect();
        match overlap_with(&object, &others) {
            None => Ok(()),
            Some((j, depth)) => {
                let mut ids = [object.id.clone(), others[j].id.clone()];
                ids.sort();
                let [first, second] = ids;
                Err(invalid(WorldError::Overlap { first, second, depth, limit: MAX_OVERLAP }))
            }
        }
    }

    fn plan(&self, world: &WorldMsg, request: &PlanRequest, threads: usize, stop: &StopFlag) -> Result<PlanMsg, ErrorMsg> {
        let core_world = self.world(world)?;
        let core_request = CorePlanRequest {
            target: request.target.clone(),
            arms: arms(&request.arms),
            checks: convert::checks_from_msg(request.checks),
        };
        let plan = planning::plan_watching(&core_world, &self.robot, &self.params, &core_request, threads, stop).map_err(plan_error)?;
        let mut msg = convert::plan_to_msg(&plan, "", world.revision);
        msg.alternatives = request.alternatives.clone();
        Ok(msg)
    }

    fn rank_candidates(&self, world: &WorldMsg, candidates: &[String], arms_allowed: &[ArmName]) -> Vec<f64> {
        let Ok(core_world) = self.world(world) else {
            return vec![f64::INFINITY; candidates.len()];
        };
        let allowed = arms(arms_allowed);
        candidates
            .iter()
            .map(|id| planning::best_root_p(&core_world, &self.params, id, &allowed).unwrap_or(f64::INFINITY))
            .collect()
    }

    fn explain(&self, world: &WorldMsg, request: &ExplainRequest) -> Result<ExplainReply, ErrorMsg> {
        let core_world = self.world(world)?;
        let allowed = request.arms.as_deref().map(arms).unwrap_or_else(|| crate::planner::arm::Arm::BOTH.to_vec());
        let checks = convert::checks_from_msg(request.checks.unwrap_or_default());
        let explanation =
            planning::explain(&core_world, &self.robot, &self.params, &request.object, &allowed, checks).map_err(plan_error)?;
        Ok(convert::explanation_to_msg(&explanation, world.revision))
    }

    fn validate_joints(&self, joints: &BTreeMap<String, f64>) -> Result<(), ErrorMsg> {
        let model = self.robot.model();
        for (name, &value) in joints {
            let Some(joint) = model.joint_id(name) else {
                return Err(invalid(format!("joint {name:?} is no joint of robot {:?}", model.name)));
            };
            let [lower, upper] = model.joints[joint].limits;
            if !value.is_finite() || value < lower - MEASURED_LIMIT_SLACK || value > upper + MEASURED_LIMIT_SLACK {
                return Err(invalid(format!(
                    "joint {name:?} measured at {value} is outside its limits [{lower}, {upper}] (by more than {MEASURED_LIMIT_SLACK})"
                )));
            }
        }
        Ok(())
    }

    fn hold_at_joints(&self, object: &ObjectMsg, step: &StepMsg, joints: &BTreeMap<String, f64>) -> Result<HoldMsg, ErrorMsg> {
        let model = self.robot.model();
        // Mimic and fixed joints follow from the others: the hold names the variables only.
        let variables: BTreeMap<String, f64> = joints.iter().filter(|(name, _)| model.variable_id(name).is_some()).map(|(n, &v)| (n.clone(), v)).collect();
        let mut q = self.robot.rest_configuration();
        set_posture(model, &variables, &mut q).map_err(invalid)?;
        let arm = convert::arm_from_msg(step.arm);
        let hand = self.robot.tcp_pose(arm, &q).translation.vector;
        let grasped = convert::object_from_msg(object);
        let frame = ObjectFrame::at(grasped.centre())
            .ok_or_else(|| invalid(format!("object {:?} stands on the robot's axis: it has no grasp pose", object.id)))?;
        let grasp = grasp_poses(&self.params, &grasped, &frame.approach_direction(arm, step.phi)).grasp.translation.vector;
        let moved = hand - grasp;
        Ok(HoldMsg { joints: variables, position: [0, 1, 2].map(|i| object.position[i] + moved[i]) })
    }

    fn hold_by_ik(&self, object: &ObjectMsg, step: &StepMsg) -> Result<HoldMsg, ErrorMsg> {
        let arm = convert::arm_from_msg(step.arm);
        let grasped = convert::object_from_msg(object);
        let frame = ObjectFrame::at(grasped.centre())
            .ok_or_else(|| invalid(format!("object {:?} stands on the robot's axis: it has no grasp pose", object.id)))?;
        let u = frame.approach_direction(arm, step.phi);
        let rest = self.robot.rest_configuration();
        let configs = solve_grasp(&self.robot, &self.params, &rest, &grasped, arm, &u).ok_or_else(|| {
            invalid(format!(
                "IK finds no posture of the {} arm for the grasp of {:?} at phi {:.4} rad where it stood",
                step.arm.as_str(),
                object.id,
                step.phi
            ))
        })?;
        let names = self.robot.variable_names();
        let joints = self.robot.arm_variables(arm).into_iter().map(|v| (names[v].clone(), configs.lift[v])).collect();
        self.hold_at_joints(object, step, &joints)
    }
}

/// How far (radians, or metres for a prismatic joint) a measured joint may stand outside its
/// limits: encoders and controllers overshoot a little, and more than this is a wrong report.
pub const MEASURED_LIMIT_SLACK: f64 = 0.02;

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use clearway_proto::{ShapeMsg, WaypointName};

    use super::*;
    use crate::planner::arm::Arm;

    fn bottle() -> ObjectMsg {
        ObjectMsg {
            id: "bottle_1".into(),
            label: "bottle".into(),
            attributes: BTreeMap::new(),
            movable: true,
            position: [0.6, -0.15, 0.0],
            shape: ShapeMsg::Cylinder { radius: 0.035, height: 0.25 },
            stamp: None,
        }
    }

    fn held(joints: &[(&str, f64)]) -> HeldMsg {
        let joints = joints.iter().map(|&(n, v)| (n.to_owned(), v)).collect();
        HeldMsg { arm: ArmName::Right, object: bottle(), hold: Some(HoldMsg { joints, position: [0.6, -0.15, 0.05] }) }
    }

    #[test]
    fn a_hold_gives_the_planner_the_arm_posture_and_the_raised_object() {
        let backend = PlannerBackend::new(&Config::default()).unwrap();
        let object = backend.held_object(&held(&[("right_arm_joint4", 1.2)])).unwrap().unwrap();
        assert_eq!(object.arm, Arm::Right);
        assert_eq!(object.object.position, [0.6, -0.15, 0.05]);
        let names = backend.robot.variable_names();
        let rest = backend.robot.rest_configuration();
        for (v, name) in names.iter().enumerate() {
            let expected = if name == "right_arm_joint4" { 1.2 } else { rest[v] };
            assert_eq!(object.configuration[v], expected, "{name}");
        }
        let without = HeldMsg { hold: None, ..held(&[]) };
        assert_eq!(backend.held_object(&without).unwrap(), None, "no hold: the arm at rest, no obstacle");
    }

    #[test]
    fn a_hold_naming_a_joint_the_robot_lacks_is_refused() {
        let backend = PlannerBackend::new(&Config::default()).unwrap();
        let err = backend.held_object(&held(&[("tail_joint", 0.3)])).unwrap_err();
        assert_eq!(err.code, ErrorCode::InvalidValue);
        assert!(err.message.contains("\"bottle_1\"") && err.message.contains("\"tail_joint\""), "{}", err.message);
    }

    /// The right arm's grasp of the bottle alone on the table, planned with full checks.
    fn planned_grasp(backend: &PlannerBackend) -> StepMsg {
        planned_grasp_with(backend, clearway_proto::ChecksMode::Full)
    }

    /// The right arm's grasp of the bottle alone on the table, planned with `checks`.
    fn planned_grasp_with(backend: &PlannerBackend, checks: clearway_proto::ChecksMode) -> StepMsg {
        let world = WorldMsg {
            robot: "justin".into(),
            revision: 1,
            table: crate::service::world_model::default_table(),
            objects: vec![bottle()],
            held: vec![],
        };
        let request = PlanRequest {
            target: "bottle_1".into(),
            alternatives: vec![],
            arms: vec![ArmName::Right],
            checks,
            words: Default::default(),
        };
        let plan = backend.plan(&world, &request, 1, &StopFlag::default()).unwrap();
        assert_eq!(plan.status, clearway_proto::PlanOutcome::Ok, "{:?}", plan.reason);
        plan.steps.into_iter().last().unwrap()
    }

    #[test]
    fn a_hold_at_measured_joints_moves_the_object_with_the_hand() {
        let backend = PlannerBackend::new(&Config::default()).unwrap();
        let step = planned_grasp(&backend);
        let at = |name: clearway_proto::WaypointName| step.waypoints.iter().find(|w| w.name == name).unwrap();
        let (grasp, lift, pregrasp) = (at(WaypointName::Grasp), at(WaypointName::Lift), at(WaypointName::Pregrasp));
        // Measured where the plan put the arm: the plan's own hold, to the IK's tolerance.
        for (measured, expected) in [(lift, lift.tcp.position), (pregrasp, pregrasp.tcp.position)] {
            let hold = backend.hold_at_joints(&bottle(), &step, &measured.joints).unwrap();
            assert_eq!(hold.joints, measured.joints);
            let moved: Vec<f64> = (0..3).map(|i| bottle().position[i] + expected[i] - grasp.tcp.position[i]).collect();
            assert!(hold.position.iter().zip(&moved).all(|(h, m)| (h - m).abs() < 2e-4), "{:?}: {:?} against {moved:?}", measured.name, hold.position);
        }
        // Mimic joints follow their leaders: accepted, and left out of the hold.
        let mut with_mimic = lift.joints.clone();
        with_mimic.insert("torso_joint4a".into(), 0.0);
        let hold = backend.hold_at_joints(&bottle(), &step, &with_mimic).unwrap();
        assert_eq!(hold.joints, lift.joints);
    }

    #[test]
    fn a_heuristic_grasp_without_joints_holds_where_the_full_checks_ik_puts_the_arm() {
        let backend = PlannerBackend::new(&Config::default()).unwrap();
        let full = planned_grasp(&backend);
        let step = planned_grasp_with(&backend, clearway_proto::ChecksMode::Heuristic);
        assert!(step.waypoints.iter().all(|w| w.joints.is_empty()) && step.sector == full.sector && step.phi == full.phi);
        let hold = backend.hold_by_ik(&bottle(), &step).unwrap();
        // The same three solves as the full checks': the full plan's lift, bit for bit, at
        // the right arm's variables (the others stay at rest).
        let at = |name: WaypointName| full.waypoints.iter().find(|w| w.name == name).unwrap();
        let arm: BTreeMap<String, f64> = at(WaypointName::Lift).joints.iter().filter(|(n, _)| n.starts_with("right_arm_joint")).map(|(n, &v)| (n.clone(), v)).collect();
        assert_eq!(arm.len(), 7);
        assert_eq!(hold.joints, arm);
        let rise = at(WaypointName::Lift).tcp.position[2] - at(WaypointName::Grasp).tcp.position[2];
        let expected = [bottle().position[0], bottle().position[1], bottle().position[2] + rise];
        assert!(hold.position.iter().zip(&expected).all(|(h, e)| (h - e).abs() < 2e-4), "{:?} against {expected:?}", hold.position);
        // Where the arm cannot reach the object, there is no estimate.
        let far = ObjectMsg { position: [1.6, -0.9, 0.0], ..bottle() };
        let err = backend.hold_by_ik(&far, &step).unwrap_err();
        assert!(err.message.contains("IK finds no posture of the right arm") && err.message.contains("\"bottle_1\""), "{}", err.message);
    }

    #[test]
    fn measured_joints_are_the_robots_and_within_their_limits() {
        let backend = PlannerBackend::new(&Config::default()).unwrap();
        let joints = |pairs: &[(&str, f64)]| pairs.iter().map(|&(n, v)| (n.to_owned(), v)).collect::<BTreeMap<_, _>>();
        let [lower, upper] = backend.robot.model().variables.iter().find(|v| v.name == "right_arm_joint2").unwrap().limits;
        assert!(backend.validate_joints(&joints(&[("right_arm_joint2", upper + 0.01), ("left_arm_joint1", 0.0)])).is_ok(), "a little overshoot");
        let err = backend.validate_joints(&joints(&[("right_arm_joint2", lower - 0.1)])).unwrap_err();
        assert!(err.message.contains("\"right_arm_joint2\"") && err.message.contains("outside its limits"), "{}", err.message);
        let err = backend.validate_joints(&joints(&[("tail_joint", 0.0)])).unwrap_err();
        assert!(err.message.contains("\"tail_joint\" is no joint of robot"), "{}", err.message);
        assert!(backend.validate_joints(&joints(&[("right_arm_joint1", f64::NAN)])).is_err());
    }
}
