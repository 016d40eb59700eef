//! The planning backend `clearwayd` runs, chosen in this one place.
//!
//! Until the planning core is wired in here, this is a **stand-in**: `StandInBackend` plans a
//! single direct grasp of the target (no accessibility histogram, no removal tree, no IK), so
//! that the service, its wire behaviour and `--demo` run end to end. Replace `default_backend`
//! with the planning core's backend.

use std::sync::Arc;

use clearway_proto::{
    ArmName, DiagnosticsMsg, ErrorCode, ErrorMsg, ExplainReply, ExplainRequest, ObjectMsg, PlanMsg, PlanOutcome,
    SceneMsg, StepAction, StepMsg, WorldMsg,
};

use super::backend::{PlanRequest, PlanningBackend};
use super::config::Config;

/// The backend for `config`.
pub fn default_backend(_config: &Config) -> Arc<dyn PlanningBackend> {
    Arc::new(StandInBackend)
}

/// Direct grasp of the target from the robot's side, nothing else (see the module doc).
#[derive(Debug, Clone, Copy, Default)]
pub struct StandInBackend;

impl PlanningBackend for StandInBackend {
    fn validate_scene(&self, _scene: &SceneMsg) -> Result<(), ErrorMsg> {
        Ok(())
    }

    fn validate_object(&self, _object: &ObjectMsg) -> Result<(), ErrorMsg> {
        Ok(())
    }

    fn plan(&self, world: &WorldMsg, request: &PlanRequest) -> Result<PlanMsg, ErrorMsg> {
        let target = world.objects.iter().find(|o| o.id == request.target).ok_or_else(|| ErrorMsg {
            code: ErrorCode::UnknownObject,
            message: format!("object {:?} is not on the table", request.target),
        })?;
        let arm = request.arms.first().copied().unwrap_or(ArmName::Right);
        // Approach straight from the robot: the direction from the target towards the base.
        let phi = (-target.position[1]).atan2(-target.position[0]);
        Ok(PlanMsg {
            plan_id: String::new(),
            world_revision: world.revision,
            status: PlanOutcome::Ok,
            reason: None,
            target: request.target.clone(),
            alternatives: request.alternatives.clone(),
            arms: request.arms.clone(),
            checks: request.checks,
            steps: vec![StepMsg {
                action: StepAction::Grasp,
                object: request.target.clone(),
                arm,
                sector: 0,
                phi,
                p: 0.0,
                place: None,
                waypoints: vec![],
            }],
            diagnostics: DiagnosticsMsg::default(),
        })
    }

    fn rank_candidates(&self, world: &WorldMsg, candidates: &[String], _arms: &[ArmName]) -> Vec<f64> {
        // Nearer the robot counts as more accessible.
        candidates
            .iter()
            .map(|id| {
                world.objects.iter().find(|o| &o.id == id).map_or(f64::INFINITY, |o| o.position[0].hypot(o.position[1]))
            })
            .collect()
    }

    fn explain(&self, _world: &WorldMsg, request: &ExplainRequest) -> Result<ExplainReply, ErrorMsg> {
        Err(ErrorMsg {
            code: ErrorCode::Unavailable,
            message: format!("explain {:?}: this build has no planning core behind the service", request.object),
        })
    }
}
