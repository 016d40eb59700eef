//! An ambiguous command ("the green bottle" among two) means any object that fits it: when
//! the most accessible match cannot be planned (out of reach, walled in), the next matches
//! are tried before the command is answered as infeasible.
//!
//! Ranking looks at accessibility only (the histograms, no IK), so the best-ranked match can
//! be one the arms cannot reach while another is easy; a person asking for "the green bottle"
//! expects the reachable one.

use clearway_proto::{ErrorMsg, PlanMsg, PlanOutcome, WorldMsg};

use super::backend::{PlanRequest, PlanningBackend};
use crate::planner::stop_flag::StopFlag;

/// How many other matches are tried after the first: each costs a plan.
pub const MAX_FALLBACK_TARGETS: usize = 3;

/// The plan for `request`'s target, or, when it is infeasible, for the first of its
/// alternatives (in rank order, at most [`MAX_FALLBACK_TARGETS`]) that is feasible; with the
/// request it answers (its target the one planned, the others its alternatives). When none
/// is feasible, the first target's infeasible plan.
pub fn plan_first_feasible(
    backend: &dyn PlanningBackend,
    world: &WorldMsg,
    request: PlanRequest,
    threads: usize,
    stop: &StopFlag,
) -> Result<(PlanMsg, PlanRequest), ErrorMsg> {
    let first = backend.plan(world, &request, threads, stop)?;
    if first.status == PlanOutcome::Ok {
        return Ok((first, request));
    }
    for alternative in request.alternatives.iter().take(MAX_FALLBACK_TARGETS) {
        let mut others = vec![request.target.clone()];
        others.extend(request.alternatives.iter().filter(|id| *id != alternative).cloned());
        let tried = PlanRequest { target: alternative.clone(), alternatives: others, ..request.clone() };
        let plan = backend.plan(world, &tried, threads, stop)?;
        if plan.status == PlanOutcome::Ok {
            tracing::info!(
                passed_over = %request.target,
                target = %alternative,
                "the most accessible match cannot be planned ({}); another match can",
                first.reason.as_ref().map_or("infeasible", |r| r.message.as_str())
            );
            return Ok((plan, tried));
        }
    }
    Ok((first, request))
}
