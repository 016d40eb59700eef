//! Every plan the daemon made, its life-cycle state, and what executor feedback does:
//! a succeeded remove moves the object, a succeeded grasp attaches the target to the hand,
//! a failed step fails the plan and asks for a replan.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use clearway_proto::{
    ArmName, ErrorCode, ErrorMsg, FeedbackMsg, HoldMsg, ObjectMsg, PlanMsg, PlanOutcome, PlanState, PlanStatusMsg, StepAction, StepEvent, StepMsg,
    WorldMsg,
};

use super::backend::{PlanRequest, StopFlag};
use super::command::BusyArms;
use super::invalidation::{is_invalidated, touched_objects, Staleness};
use super::world_model::WorldModel;

/// One plan and where it stands.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRecord {
    /// The plan as published.
    pub plan: PlanMsg,
    /// The request it answers (replans reuse it).
    pub request: PlanRequest,
    /// Its state.
    pub state: PlanState,
    /// The index of the first step not yet succeeded.
    pub next_step: usize,
    /// The target as it stood in the world the plan was made on. Perception may report the
    /// target gone from the table (it is in the hand) before the executor reports the grasp
    /// succeeded; the grasp then attaches this copy.
    pub target_object: Option<ObjectMsg>,
    /// The world the plan was made on, while it waits (ready): later worlds are compared with
    /// it. Dropped when the plan leaves `ready`, so that finished plans hold no world.
    made_on: Option<Arc<WorldMsg>>,
    /// Since when the daemon waits for an executor, for [`PlanBook::expire`]: while ready,
    /// since the command (a replacement made for a world change keeps its predecessor's);
    /// while executing, since the last feedback.
    waiting_since: Instant,
    /// Insertion order, for evicting the oldest finished plans.
    seq: u64,
    /// The plan that superseded this one, when one did.
    superseded_by: Option<String>,
    /// A step failed and its replan is being made.
    replan_pending: bool,
    /// Cancelled on request ([`PlanBook::cancel`]).
    cancelled: bool,
    /// The executor that claimed the plan with its first feedback naming one.
    executor: Option<String>,
}

impl PlanRecord {
    fn is_finished(&self) -> bool {
        matches!(self.state, PlanState::Done | PlanState::Failed | PlanState::Superseded)
    }

    /// Moves the plan on from `ready` (or any state) to `state`.
    fn enter(&mut self, state: PlanState) {
        self.state = state;
        if state != PlanState::Ready {
            self.made_on = None;
        }
    }

    /// Since when the daemon waits for an executor (see the field).
    pub fn waiting_since(&self) -> Instant {
        self.waiting_since
    }
}

/// What recording a plan did.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// The plan's state: `ready` when it has steps, `failed` when infeasible.
    pub state: PlanState,
    /// Statuses of waiting plans the book forgot to make room ([`MAX_KEPT_PLANS`]).
    pub forgotten: Vec<PlanStatusMsg>,
}

/// How many plans the book keeps, so a long-running daemon's memory stays flat. Beyond it
/// the oldest finished plans (done, failed, superseded) are forgotten first, then the oldest
/// waiting (ready) ones, which no executor took up while 256 newer plans were made; a plan
/// being executed is never forgotten. Feedback for a forgotten plan is refused like feedback
/// for an unknown one.
pub const MAX_KEPT_PLANS: usize = 256;

/// What one feedback message did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FeedbackOutcome {
    /// Status changes to publish, in order.
    pub statuses: Vec<PlanStatusMsg>,
    /// Whether the world changed (a step's effect was applied).
    pub world_changed: bool,
    /// A failed step: replan this request and supersede this plan id.
    pub replan: Option<(String, PlanRequest)>,
    /// An effect that could not be applied (the object had left the world), for the log and
    /// the executor.
    pub warning: Option<String>,
}

/// All plans by id, and the id generator.
#[derive(Debug, Clone)]
pub struct PlanBook {
    prefix: String,
    next_seq: u64,
    plans: BTreeMap<String, PlanRecord>,
    inserted: u64,
    /// Waiting plans whose replacement is being planned because the world changed.
    replanning: std::collections::BTreeSet<String>,
    /// Ids given out for plans still being made.
    being_made: BTreeMap<String, BeingMade>,
    /// Ids given out for plans that were never published (planning failed, the plan was
    /// cancelled while made, or withdrawn), with their last status, the newest
    /// [`MAX_KEPT_PLANS`] in the order they ended: a cancel or feedback naming one is told
    /// what became of it, not that the daemon never made it.
    unpublished: std::collections::VecDeque<PlanStatusMsg>,
}

/// The published plan that a plan being made is to replace.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Replaces {
    /// A waiting plan that a world change made stale: the replacement is withdrawn when that
    /// plan leaves `ready` first (an executor started it, or it was cancelled or expired).
    Waiting(String),
    /// A plan whose step failed: the replan is withdrawn when that plan is cancelled.
    FailedStep(String),
}

/// A plan being made, as far as the book knows it.
#[derive(Debug, Clone, Default)]
struct BeingMade {
    /// The status of its cancel, when one came meanwhile.
    cancel: Option<PlanStatusMsg>,
    /// Set to stop its search: by its cancel, or when what it replaces makes it moot (see
    /// [`Replaces`]): a withdrawn plan's search is wasted work that holds planning threads.
    stop: Arc<StopFlag>,
    /// The plan it replaces, if any.
    replaces: Option<Replaces>,
}

/// Stops the searches of the plans being made to replace waiting plan `plan_id`, which has
/// just left `ready`: each would be withdrawn when done.
fn stop_replacements_of(being_made: &BTreeMap<String, BeingMade>, plan_id: &str) {
    for made in being_made.values() {
        if matches!(&made.replaces, Some(Replaces::Waiting(old)) if old == plan_id) {
            made.stop.stop();
        }
    }
}

fn invalid(message: String) -> ErrorMsg {
    ErrorMsg { code: ErrorCode::InvalidValue, message }
}

/// The status message of plan `plan_id` entering `state`.
pub fn status(plan_id: &str, state: PlanState, world_revision: u64) -> PlanStatusMsg {
    PlanStatusMsg { plan_id: plan_id.to_owned(), state, world_revision, superseded_by: None, message: None, executor: None }
}

/// The status message of plan `plan_id` failing, and why.
pub fn failed(plan_id: &str, world_revision: u64, why: String) -> PlanStatusMsg {
    PlanStatusMsg { message: Some(why), ..status(plan_id, PlanState::Failed, world_revision) }
}

impl PlanBook {
    /// An empty book whose ids are `{prefix}-{n}`; the prefix keeps ids unique across restarts.
    pub fn new(prefix: &str) -> Self {
        Self { prefix: prefix.to_owned(), next_seq: 1, plans: BTreeMap::new(), inserted: 0, replanning: Default::default(), being_made: BTreeMap::new(), unpublished: Default::default() }
    }

    /// Notes that waiting plan `plan_id` is being replanned for a world change; false when it
    /// already is. A burst of updates near a plan then costs one replan, not one per update:
    /// the replacement is checked against the world when it is done and replanned again if a
    /// later update made it stale.
    pub fn begin_replan(&mut self, plan_id: &str) -> bool {
        self.replanning.insert(plan_id.to_owned())
    }

    /// The replan that [`Self::begin_replan`] noted is over.
    pub fn end_replan(&mut self, plan_id: &str) {
        self.replanning.remove(plan_id);
    }

    /// A fresh plan id.
    ///
    /// The id counts as being made until [`Self::made`] says the plan is done (recorded or
    /// not), so that a cancel can reach a plan whose `planning` status is out already.
    pub fn next_id(&mut self) -> String {
        self.start_plan(None).0
    }

    /// [`Self::next_id`] for a plan about to be made, with the flag that stops its search:
    /// set by its cancel, and by what happens to the plan it `replaces` (see [`Replaces`]).
    pub fn start_plan(&mut self, replaces: Option<Replaces>) -> (String, Arc<StopFlag>) {
        let id = format!("{}-{}", self.prefix, self.next_seq);
        self.next_seq += 1;
        let made = BeingMade { replaces, ..BeingMade::default() };
        let stop = Arc::clone(&made.stop);
        self.being_made.insert(id.clone(), made);
        (id, stop)
    }

    /// The plan `plan_id` is made (or could not be): the status of the cancel that came while
    /// it was made, if one did, in which case it must not be recorded or published.
    pub fn made(&mut self, plan_id: &str) -> Option<PlanStatusMsg> {
        self.being_made.remove(plan_id).and_then(|made| made.cancel)
    }

    /// Notes that the plan of `last` (its final status, already published) ended without
    /// being published.
    pub fn never_published(&mut self, last: PlanStatusMsg) {
        if self.unpublished.len() == MAX_KEPT_PLANS {
            self.unpublished.pop_front();
        }
        self.unpublished.push_back(last);
    }

    /// Why plan `plan_id`, which the book has no record of, was never published: "plan ...
    /// was never published; its last status was ...", when it is one of those.
    fn never_published_reason(&self, plan_id: &str) -> Option<String> {
        self.unpublished.iter().rev().find(|s| s.plan_id == plan_id).map(|last| {
            format!(
                "plan {plan_id:?} was never published; its last status was {}: {:?}",
                last.state.as_str(),
                last.message.as_deref().unwrap_or("no reason given")
            )
        })
    }

    /// Whether plan `plan_id` (a failed one whose step is being replanned) was cancelled, so
    /// that its replacement must be withdrawn.
    pub fn is_cancelled(&self, plan_id: &str) -> bool {
        self.plans.get(plan_id).is_some_and(|r| r.cancelled)
    }

    /// The replan after plan `plan_id`'s failed step is over, made or not.
    pub fn replan_ended(&mut self, plan_id: &str) {
        if let Some(record) = self.plans.get_mut(plan_id) {
            record.replan_pending = false;
        }
    }

    /// One plan.
    pub fn get(&self, plan_id: &str) -> Option<&PlanRecord> {
        self.plans.get(plan_id)
    }

    /// Records a published plan made on `made_on`, whose command waits since now.
    pub fn insert(&mut self, plan: PlanMsg, request: PlanRequest, made_on: Arc<WorldMsg>) -> Recorded {
        self.insert_waiting_since(plan, request, made_on, Instant::now())
    }

    /// [`Self::insert`] for a command that waits since `waiting_since`.
    pub fn insert_waiting_since(&mut self, plan: PlanMsg, request: PlanRequest, made_on: Arc<WorldMsg>, waiting_since: Instant) -> Recorded {
        let state = if plan.status == PlanOutcome::Ok { PlanState::Ready } else { PlanState::Failed };
        self.inserted += 1;
        let target_object = made_on.objects.iter().find(|o| o.id == plan.target).cloned();
        let made_on = (state == PlanState::Ready).then_some(made_on);
        let record = PlanRecord { plan, request, state, next_step: 0, target_object, made_on, waiting_since, seq: self.inserted, superseded_by: None, replan_pending: false, cancelled: false, executor: None };
        self.plans.insert(record.plan.plan_id.clone(), record);
        let forgotten = self.evict_finished();
        Recorded { state, forgotten }
    }

    /// How many plans the book holds.
    pub fn len(&self) -> usize {
        self.plans.len()
    }

    /// Whether the book holds no plan.
    pub fn is_empty(&self) -> bool {
        self.plans.is_empty()
    }

    /// Forgets the plans beyond [`MAX_KEPT_PLANS`]; returns a `failed` status for each waiting
    /// one, which would otherwise wait for ever as far as its commander can tell.
    fn evict_finished(&mut self) -> Vec<PlanStatusMsg> {
        if self.plans.len() <= MAX_KEPT_PLANS {
            return Vec::new();
        }
        // Finished plans sort before waiting ones, older before newer.
        let mut evictable: Vec<(bool, u64, String)> = self
            .plans
            .values()
            .filter(|r| r.state != PlanState::Executing)
            .map(|r| (!r.is_finished(), r.seq, r.plan.plan_id.clone()))
            .collect();
        evictable.sort_unstable();
        let excess = self.plans.len() - MAX_KEPT_PLANS;
        let mut forgotten = Vec::new();
        for (_, _, id) in evictable.into_iter().take(excess) {
            let Some(record) = self.plans.remove(&id) else { continue };
            if record.state == PlanState::Ready {
                let revision = record.made_on.as_ref().map_or(record.plan.world_revision, |w| w.revision);
                forgotten.push(failed(
                    &id,
                    revision,
                    format!("not taken up: {MAX_KEPT_PLANS} newer plans were made while it waited, and the daemon keeps {MAX_KEPT_PLANS}; send the command again"),
                ));
            }
        }
        forgotten
    }

    /// Ids of waiting (`ready`) plans that the world `now` invalidates, each compared with the
    /// world it was made on.
    pub fn invalidated(&self, now: &WorldMsg, rules: &Staleness) -> Vec<String> {
        self.plans
            .values()
            .filter(|r| r.state == PlanState::Ready && r.made_on.as_ref().is_some_and(|made_on| is_invalidated(&r.plan, made_on, now, rules)))
            .map(|r| r.plan.plan_id.clone())
            .collect()
    }

    /// Fails the plans the daemon waited for too long at `now`: ready ones that no executor
    /// started within `ready_timeout` of their command ("not taken up"), and executing ones
    /// with no feedback for `silence_timeout` (the executor is taken as gone, and the arms and
    /// objects it held back are free again). A zero timeout never expires. Their feedback is
    /// refused from then on, as for any finished plan; the commander sends the command again
    /// if it still wants it done. Returns their statuses.
    pub fn expire(&mut self, ready_timeout: Duration, silence_timeout: Duration, now: Instant, world_revision: u64) -> Vec<PlanStatusMsg> {
        let mut statuses = Vec::new();
        for record in self.plans.values_mut() {
            let waited = now.checked_duration_since(record.waiting_since).unwrap_or_default();
            let why = match record.state {
                PlanState::Ready if !ready_timeout.is_zero() && waited > ready_timeout => format!(
                    "not taken up: no executor started it within {} s of the command (replan.ready_timeout_s); send the command again",
                    ready_timeout.as_secs()
                ),
                PlanState::Executing if !silence_timeout.is_zero() && waited > silence_timeout => format!(
                    "the executor went silent: no feedback for {} s (replan.executor_silence_s), with {} of its {} steps \
                     reported done; the world keeps the effects reported so far",
                    silence_timeout.as_secs(),
                    record.next_step,
                    record.plan.steps.len()
                ),
                _ => continue,
            };
            if record.state == PlanState::Ready {
                stop_replacements_of(&self.being_made, &record.plan.plan_id);
            }
            record.enter(PlanState::Failed);
            statuses.push(failed(&record.plan.plan_id, world_revision, why));
        }
        statuses
    }

    /// Cancels plan `plan_id` on a commander's request: a waiting (ready) plan is withdrawn,
    /// an executing one is stopped, and either fails with a message that says so and why
    /// (`reason`, when given). Its arms and objects are free at once, and its feedback is
    /// refused from then on, as for any finished plan: the executor is to stop when it sees
    /// the status, and the world keeps the effects reported before the cancel (perception
    /// tells where a step cut short left things). No replan follows.
    ///
    /// A plan still being made is cancelled too: it is then never recorded nor published
    /// ([`Self::made`]). A failed plan whose step is being replanned is cancelled by
    /// withdrawing that replan ([`Self::is_cancelled`]). Other finished plans, and plans the
    /// book does not know, are refused with the reason.
    pub fn cancel(&mut self, plan_id: &str, reason: Option<&str>, world_revision: u64) -> Result<PlanStatusMsg, ErrorMsg> {
        let why = match reason.map(str::trim).filter(|r| !r.is_empty()) {
            Some(reason) => format!("cancelled: {reason}"),
            None => "cancelled on request".to_owned(),
        };
        if let Some(made) = self.being_made.get_mut(plan_id) {
            if made.cancel.is_some() {
                return Err(invalid(format!("plan {plan_id:?} is cancelled already, while it is being made; there is nothing to cancel")));
            }
            let status = failed(plan_id, world_revision, format!("{why}, while it was being made: it will not be published"));
            made.cancel = Some(status.clone());
            made.stop.stop();
            return Ok(status);
        }
        let Some(record) = self.plans.get_mut(plan_id) else {
            return Err(invalid(match self.never_published_reason(plan_id) {
                Some(reason) => format!("there is nothing to cancel: {reason}"),
                None => format!("there is no plan {plan_id:?} to cancel: this daemon did not make it or no longer keeps it (it keeps the newest {MAX_KEPT_PLANS})"),
            }));
        };
        let why = match record.state {
            PlanState::Ready => format!("{why}; it had not started"),
            PlanState::Executing => format!(
                "{why}, after {} of its {} steps; the world keeps the effects of the steps reported done",
                record.next_step,
                record.plan.steps.len()
            ),
            PlanState::Failed if record.replan_pending && !record.cancelled => {
                for made in self.being_made.values() {
                    if matches!(&made.replaces, Some(Replaces::FailedStep(old)) if old == plan_id) {
                        made.stop.stop();
                    }
                }
                format!("{why}: a step had failed, and the replan being made for it is withdrawn")
            }
            PlanState::Superseded if record.superseded_by.is_some() => {
                let by = record.superseded_by.clone().unwrap_or_default();
                return Err(invalid(format!("plan {plan_id:?} is superseded already, by plan {by:?}{}", self.successor_note(&by, "cancel"))));
            }
            _ if record.cancelled => return Err(invalid(format!("plan {plan_id:?} is cancelled already; there is nothing to cancel"))),
            state => {
                return Err(invalid(format!("plan {plan_id:?} is {} already; there is nothing to cancel", state.as_str())));
            }
        };
        if record.state == PlanState::Ready {
            stop_replacements_of(&self.being_made, plan_id);
        }
        record.enter(PlanState::Failed);
        record.cancelled = true;
        Ok(failed(plan_id, world_revision, why))
    }

    /// What became of plan `by`, which superseded another, for a message about that other
    /// plan: ": {action} that one" while it is ready or executing, else its state (following
    /// the plans that superseded it in turn, so that the message names the live one).
    fn successor_note(&self, by: &str, action: &str) -> String {
        let mut at = by;
        // Each plan supersedes an older one, so the chain ends; the bound is for safety.
        for _ in 0..=MAX_KEPT_PLANS {
            match self.plans.get(at) {
                Some(r) if r.state == PlanState::Superseded && r.superseded_by.is_some() => at = r.superseded_by.as_deref().unwrap_or_default(),
                found => {
                    let then = if at == by { String::new() } else { format!(", itself superseded by plan {at:?}") };
                    return match found {
                        Some(r) if matches!(r.state, PlanState::Ready | PlanState::Executing) => format!("{then}: {action} that one"),
                        Some(r) => format!("{then}, which is {}: there is nothing to {action}", r.state.as_str()),
                        None => format!("{then}, which this daemon no longer keeps: there is nothing to {action}"),
                    };
                }
            }
        }
        String::new()
    }

    /// The arms that executing plans still need for their remaining steps, each with one such
    /// plan's id.
    pub fn busy_arms(&self) -> BusyArms {
        let mut busy: BusyArms = Vec::new();
        for record in self.plans.values().filter(|r| r.state == PlanState::Executing) {
            for step in &record.plan.steps[record.next_step..] {
                if !busy.iter().any(|(arm, _)| *arm == step.arm) {
                    busy.push((step.arm, record.plan.plan_id.clone()));
                }
            }
        }
        busy
    }

    /// Whether `plan_id` is still waiting for an executor.
    pub fn is_ready(&self, plan_id: &str) -> bool {
        self.plans.get(plan_id).is_some_and(|r| r.state == PlanState::Ready)
    }

    /// Marks a plan superseded (by `by`, when a replacement exists); none when it is unknown
    /// or already superseded.
    pub fn supersede(&mut self, plan_id: &str, by: Option<&str>, reason: &str, world_revision: u64) -> Option<PlanStatusMsg> {
        let record = self.plans.get_mut(plan_id)?;
        if record.state == PlanState::Superseded {
            return None;
        }
        if record.state == PlanState::Ready {
            stop_replacements_of(&self.being_made, plan_id);
        }
        record.enter(PlanState::Superseded);
        record.superseded_by = by.map(str::to_owned);
        record.replan_pending = false;
        let mut msg = status(plan_id, PlanState::Superseded, world_revision);
        msg.superseded_by = by.map(str::to_owned);
        msg.message = Some(reason.to_owned());
        Some(msg)
    }

    /// [`Self::apply_feedback_holding`] with the holds the grasps' waypoints give: the unit
    /// tests' executors measure no joints.
    #[cfg(test)]
    pub fn apply_feedback(&mut self, world: &mut WorldModel, feedback: &FeedbackMsg) -> Result<FeedbackOutcome, ErrorMsg> {
        self.apply_feedback_holding(world, feedback, &|step, object| super::hold::hold_of(step, object.position))
    }

    /// Applies one executor event to the plan and its effect to the world; a succeeded grasp
    /// leaves the hold that `hold_for` gives (the step, and its object as it stood when
    /// grasped): the server measures it from the feedback's joints when the executor sent
    /// them. Refused feedback (unknown plan, wrong step, finished plan) changes nothing.
    pub fn apply_feedback_holding(
        &mut self,
        world: &mut WorldModel,
        feedback: &FeedbackMsg,
        hold_for: &dyn Fn(&StepMsg, &ObjectMsg) -> Option<HoldMsg>,
    ) -> Result<FeedbackOutcome, ErrorMsg> {
        let id = &feedback.plan_id;
        let Some(record) = self.plans.get(id) else {
            return Err(invalid(if self.being_made.contains_key(id) {
                format!("feedback names plan {id:?}, which is still being made: an executor gets a plan when it is published, and reports on it after that")
            } else if let Some(reason) = self.never_published_reason(id) {
                format!("feedback names a plan that is not to be executed: {reason}")
            } else {
                format!("feedback names plan {id:?}, which this daemon did not make or no longer keeps (it keeps the newest {MAX_KEPT_PLANS})")
            }));
        };
        if !matches!(record.state, PlanState::Ready | PlanState::Executing) {
            let successor = match (record.state, &record.superseded_by) {
                (PlanState::Superseded, Some(by)) => format!(" (it is superseded by plan {by:?}{})", self.successor_note(by, "execute")),
                _ => String::new(),
            };
            return Err(invalid(format!(
                "plan {:?} is {}, not ready or executing; its feedback is refused{successor}",
                feedback.plan_id,
                record.state.as_str()
            )));
        }
        if let Some(stamp) = feedback.stamp.filter(|s| !s.is_finite()) {
            return Err(invalid(format!("feedback for plan {:?} has a non-finite stamp ({stamp})", feedback.plan_id)));
        }
        if let Some(by) = &feedback.executor {
            if by.trim().is_empty() {
                return Err(invalid(format!("feedback for plan {:?} names a blank executor; give it a name, or none", feedback.plan_id)));
            }
            // An executor's name is shown in statuses and refusals beside object ids: the
            // same rules keep two names that look alike from being two executors.
            super::validate::printable_name(format_args!("feedback for plan {:?}: executor", feedback.plan_id), by)?;
            if let Some(claimed) = record.executor.as_ref().filter(|claimed| *claimed != by) {
                return Err(invalid(format!(
                    "plan {:?} is executed by executor {claimed:?}; feedback from executor {by:?} is refused: one executor runs a plan",
                    feedback.plan_id
                )));
            }
        }
        let steps = record.plan.steps.len();
        if feedback.step >= steps {
            return Err(invalid(format!("plan {:?} has {steps} steps; step {} does not exist", feedback.plan_id, feedback.step)));
        }
        if feedback.step != record.next_step {
            return Err(invalid(format!(
                "plan {:?} is at step {}; feedback for step {} is out of order",
                feedback.plan_id, record.next_step, feedback.step
            )));
        }
        if record.state == PlanState::Ready && feedback.event != StepEvent::Failed {
            check_hands_for(record, &self.plans, world)?;
        }
        let record = self.plans.get_mut(&feedback.plan_id).expect("looked up above");
        record.waiting_since = Instant::now();
        if record.executor.is_none() {
            record.executor = feedback.executor.clone();
        }
        let mut outcome = FeedbackOutcome::default();
        let id = feedback.plan_id.clone();
        if record.state == PlanState::Ready {
            // Started, or failed at its first step: it is no longer waiting to be replaced.
            stop_replacements_of(&self.being_made, &id);
        }
        if record.state == PlanState::Ready && feedback.event != StepEvent::Failed {
            record.enter(PlanState::Executing);
            outcome.statuses.push(PlanStatusMsg { executor: record.executor.clone(), ..status(&id, PlanState::Executing, world.revision()) });
        }
        match feedback.event {
            StepEvent::Started => {}
            StepEvent::Succeeded => {
                let step = &record.plan.steps[feedback.step];
                let effect = match (step.action, step.place) {
                    (StepAction::Remove, Some(place)) => world.move_object(&step.object, place),
                    (StepAction::Remove, None) => Err(invalid(format!("remove of {:?} has no placement", step.object))),
                    (StepAction::Grasp, _) => match (world.holding(step.arm), world.hand_holding(&step.object)) {
                        (_, Some(other)) if other != step.arm => Err(ErrorMsg {
                            code: ErrorCode::HandOccupied,
                            message: format!(
                                "{:?} is in the {} hand already, so its grasp by the {} hand is not applied",
                                step.object,
                                other.as_str(),
                                step.arm.as_str()
                            ),
                        }),
                        // Checked when the plan started; a hand can still fill since (perception
                        // put an object in it). What the hand holds is not dropped from the world.
                        (Some(held), _) if held != step.object => Err(ErrorMsg {
                            code: ErrorCode::HandOccupied,
                            message: format!(
                                "the {} hand already holds {held:?}, so the grasp of {:?} is not applied; {:?} stays where perception last saw it",
                                step.arm.as_str(),
                                step.object,
                                step.object
                            ),
                        }),
                        _ => {
                            let held_from = world.object(&step.object).or(record.target_object.as_ref());
                            let hold = held_from.and_then(|object| hold_for(step, object));
                            match (world.attach(&step.object, step.arm, hold.clone()), &record.target_object) {
                                (Err(_), Some(target)) if target.id == step.object => world.hold(target.clone(), step.arm, hold),
                                (result, _) => result,
                            }
                        }
                    },
                };
                match effect {
                    Ok(_) => {
                        outcome.world_changed = true;
                        if let Some(stamp) = feedback.stamp {
                            world.record_effect(&step.object, stamp);
                        }
                    }
                    Err(e) => outcome.warning = Some(format!("step {} of plan {id:?}: {}", feedback.step, e.message)),
                }
                record.next_step += 1;
                if record.next_step == steps {
                    record.enter(PlanState::Done);
                    outcome.statuses.push(status(&id, PlanState::Done, world.revision()));
                }
            }
            StepEvent::Failed => {
                record.enter(PlanState::Failed);
                let step = &record.plan.steps[feedback.step];
                let why = format!(
                    "step {} ({} {}) failed: {}",
                    feedback.step,
                    step.action.as_str(),
                    step.object,
                    feedback.message.as_deref().unwrap_or("no reason given")
                );
                outcome.statuses.push(failed(&id, world.revision(), why));
                record.replan_pending = true;
                outcome.replan = Some((id, record.request.clone()));
            }
        }
        Ok(outcome)
    }
}

/// Refuses to start `record` when a hand it uses is no longer free: it holds an object (the
/// plan was made while it was empty, and its replacement is on the way), or another plan being
/// executed uses the same arm; or when another plan being executed still has to act on an
/// object this one acts on. Two executions with one arm would fight over it, a grasp into a
/// full hand would lose what it holds from the world, and two hands must not take one object.
fn check_hands_for(record: &PlanRecord, plans: &BTreeMap<String, PlanRecord>, world: &WorldModel) -> Result<(), ErrorMsg> {
    let id = &record.plan.plan_id;
    let touched = touched_objects(&record.plan);
    let executing = || plans.values().filter(|other| other.state == PlanState::Executing);
    if let Some((other, object)) =
        executing().find_map(|other| other.plan.steps[other.next_step..].iter().find(|s| touched.contains(&s.object)).map(|s| (other, &s.object)))
    {
        return Err(ErrorMsg {
            code: ErrorCode::HandOccupied,
            message: format!(
                "plan {id:?} acts on {object:?}, which plan {:?} is executing on; its start is refused until that plan is done or failed",
                other.plan.plan_id
            ),
        });
    }
    let mut arms: Vec<ArmName> = record.plan.steps.iter().map(|s| s.arm).collect();
    arms.dedup();
    for arm in arms {
        let refused = |message: String| ErrorMsg { code: ErrorCode::HandOccupied, message };
        if let Some(held) = world.holding(arm) {
            return Err(refused(format!(
                "plan {id:?} uses the {} hand, which holds {held:?} since the plan was made; its start is refused, \
                 and the plan is replaced for the hands as they are now (see its status)",
                arm.as_str()
            )));
        }
        let busy = executing().find(|other| other.plan.steps[other.next_step..].iter().any(|s| s.arm == arm));
        if let Some(other) = busy {
            return Err(refused(format!(
                "plan {id:?} uses the {} arm, which plan {:?} is executing; its start is refused until that plan is done or failed",
                arm.as_str(),
                other.plan.plan_id
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::test_objects::cylinder_at;
    use clearway_proto::{ArmName, ChecksMode, DiagnosticsMsg, ObjectMsg, SceneMsg, StepMsg};

    fn obj(id: &str, x: f64, y: f64) -> ObjectMsg {
        cylinder_at(id, "can", x, y)
    }

    fn world() -> WorldModel {
        let mut w = WorldModel::new("justin", 10);
        w.replace(SceneMsg { objects: vec![obj("T", 0.62, -0.2), obj("1", 0.4, -0.29)], table: None, seq: None, stamp: None })
            .unwrap();
        w
    }

    /// The world the test plans are made on.
    fn made_on() -> Arc<WorldMsg> {
        Arc::new(world().snapshot())
    }

    fn request() -> PlanRequest {
        PlanRequest {
            target: "T".into(),
            alternatives: vec![],
            arms: vec![ArmName::Right],
            checks: ChecksMode::Full,
            words: Default::default(),
        }
    }

    fn plan(id: &str) -> PlanMsg {
        let step = |action, object: &str, place| StepMsg {
            action,
            object: object.into(),
            arm: ArmName::Right,
            sector: 9,
            phi: 0.8,
            p: 0.001,
            place,
            waypoints: vec![],
        };
        PlanMsg {
            plan_id: id.into(),
            world_revision: 1,
            status: PlanOutcome::Ok,
            reason: None,
            target: "T".into(),
            alternatives: vec![],
            arms: vec![ArmName::Right],
            checks: ChecksMode::Full,
            steps: vec![step(StepAction::Remove, "1", Some([0.4, -0.6])), step(StepAction::Grasp, "T", None)],
            diagnostics: DiagnosticsMsg::default(),
        }
    }

    fn fb(plan_id: &str, step: usize, event: StepEvent) -> FeedbackMsg {
        FeedbackMsg { plan_id: plan_id.into(), step, event, message: None, stamp: None, executor: None, joints: None }
    }

    #[test]
    fn ids_are_unique_and_key_safe() {
        let mut book = PlanBook::new("p1a2b");
        let (a, b) = (book.next_id(), book.next_id());
        assert_eq!((a.as_str(), b.as_str()), ("p1a2b-1", "p1a2b-2"));
        assert!(clearway_proto::Keys::new("justin").unwrap().plan(&a).is_ok());
    }

    #[test]
    fn executing_a_plan_moves_the_obstacle_and_attaches_the_target() {
        let mut w = world();
        let mut book = PlanBook::new("p");
        assert_eq!(book.insert(plan("p-1"), request(), made_on()).state, PlanState::Ready);
        let out = book.apply_feedback(&mut w, &fb("p-1", 0, StepEvent::Started)).unwrap();
        assert_eq!(out.statuses.iter().map(|s| s.state).collect::<Vec<_>>(), vec![PlanState::Executing]);
        assert!(!out.world_changed);
        let out = book.apply_feedback(&mut w, &fb("p-1", 0, StepEvent::Succeeded)).unwrap();
        assert!(out.world_changed && out.statuses.is_empty());
        assert_eq!(w.object("1").unwrap().position, [0.4, -0.6, 0.0]);
        assert_eq!(w.revision(), 2);
        let out = book.apply_feedback(&mut w, &fb("p-1", 1, StepEvent::Succeeded)).unwrap();
        assert_eq!(out.statuses.iter().map(|s| s.state).collect::<Vec<_>>(), vec![PlanState::Done]);
        let snap = w.snapshot();
        assert_eq!(snap.revision, 3);
        assert!(snap.objects.iter().all(|o| o.id != "T"));
        assert_eq!((snap.held[0].arm, snap.held[0].object.id.as_str()), (ArmName::Right, "T"));
        assert_eq!(book.get("p-1").unwrap().state, PlanState::Done);
        // A finished plan takes no more feedback.
        assert!(book.apply_feedback(&mut w, &fb("p-1", 1, StepEvent::Succeeded)).is_err());
    }

    #[test]
    fn a_failed_step_fails_the_plan_and_asks_for_a_replan() {
        let mut w = world();
        let mut book = PlanBook::new("p");
        let first = book.next_id();
        book.insert(plan(&first), request(), made_on());
        let mut failed = fb("p-1", 0, StepEvent::Failed);
        failed.message = Some("gripper slipped".into());
        let out = book.apply_feedback(&mut w, &failed).unwrap();
        assert_eq!(out.statuses.len(), 1);
        assert_eq!(out.statuses[0].state, PlanState::Failed);
        assert!(out.statuses[0].message.as_deref().unwrap().contains("gripper slipped"));
        assert_eq!(out.replan, Some(("p-1".to_owned(), request())));
        assert_eq!(w.revision(), 1, "a failure changes no object");
        let replacement = book.next_id();
        let sup = book.supersede("p-1", Some(&replacement), "replanned after a failed step", w.revision()).unwrap();
        assert_eq!((sup.state, sup.superseded_by.as_deref()), (PlanState::Superseded, Some("p-2")));
        assert!(book.supersede("p-1", None, "again", 1).is_none());
    }

    #[test]
    fn wrong_feedback_is_refused_and_changes_nothing() {
        let mut w = world();
        let mut book = PlanBook::new("p");
        book.insert(plan("p-1"), request(), made_on());
        for bad in [fb("nope", 0, StepEvent::Started), fb("p-1", 5, StepEvent::Succeeded), fb("p-1", 1, StepEvent::Succeeded)] {
            assert_eq!(book.apply_feedback(&mut w, &bad).unwrap_err().code, ErrorCode::InvalidValue);
        }
        assert_eq!(book.get("p-1").unwrap().state, PlanState::Ready);
        assert_eq!(w.revision(), 1);
        let mut infeasible = plan("p-2");
        infeasible.status = PlanOutcome::Infeasible;
        infeasible.steps.clear();
        assert_eq!(book.insert(infeasible, request(), made_on()).state, PlanState::Failed);
    }

    #[test]
    fn only_waiting_plans_are_invalidated() {
        let mut w = world();
        let mut book = PlanBook::new("p");
        book.insert(plan("p-1"), request(), made_on());
        book.insert(plan("p-2"), request(), made_on());
        book.apply_feedback(&mut w, &fb("p-2", 0, StepEvent::Started)).unwrap();
        let before = w.snapshot();
        w.upsert(obj("new", 0.6, -0.25)).unwrap();
        assert_eq!(before, *made_on());
        assert_eq!(book.invalidated(&w.snapshot(), &Staleness::exact(0.25)), vec!["p-1".to_owned()]);
    }

    #[test]
    fn a_grasp_reported_after_perception_lost_the_target_still_attaches_it() {
        let mut w = world();
        let target = w.snapshot().objects.iter().find(|o| o.id == "T").cloned();
        let mut book = PlanBook::new("p");
        assert_eq!(target.map(|t| t.id), Some("T".to_owned()));
        book.insert(plan("p-1"), request(), made_on());
        book.apply_feedback(&mut w, &fb("p-1", 0, StepEvent::Succeeded)).unwrap();
        // The camera sees the target leave the table before the executor reports the grasp.
        w.replace(SceneMsg { objects: vec![obj("1", 0.4, -0.6)], table: None, seq: None, stamp: None }).unwrap();
        let outcome = book.apply_feedback(&mut w, &fb("p-1", 1, StepEvent::Succeeded)).unwrap();
        assert_eq!(outcome.warning, None);
        let snapshot = w.snapshot();
        assert_eq!(snapshot.held.len(), 1);
        assert_eq!(snapshot.held[0].object.id, "T");
        assert_eq!(book.get("p-1").unwrap().state, PlanState::Done);
    }

    #[test]
    fn the_book_forgets_the_oldest_finished_plans_only() {
        let mut book = PlanBook::new("p");
        book.insert(plan("keep"), request(), made_on());
        for n in 0..(MAX_KEPT_PLANS + 50) {
            let id = format!("q-{n}");
            book.insert(plan(&id), request(), made_on());
            book.supersede(&id, None, "test", 1);
        }
        assert_eq!(book.len(), MAX_KEPT_PLANS);
        assert!(book.get("keep").is_some(), "finished plans go before a waiting one");
        assert!(book.get("q-0").is_none());
        assert!(book.get(&format!("q-{}", MAX_KEPT_PLANS + 49)).is_some());
    }

    #[test]
    fn waiting_plans_are_forgotten_oldest_first_but_executing_ones_never() {
        let mut w = world();
        let mut book = PlanBook::new("p");
        book.insert(plan("running"), request(), made_on());
        book.apply_feedback(&mut w, &fb("running", 0, StepEvent::Started)).unwrap();
        let mut forgotten = Vec::new();
        for n in 0..(MAX_KEPT_PLANS + 10) {
            forgotten.extend(book.insert(plan(&format!("w-{n}")), request(), made_on()).forgotten);
        }
        assert_eq!(book.len(), MAX_KEPT_PLANS);
        assert_eq!(book.get("running").unwrap().state, PlanState::Executing);
        // Each forgotten waiting plan fails, so that its commander does not wait for ever.
        let ids: Vec<&str> = forgotten.iter().map(|s| s.plan_id.as_str()).collect();
        assert_eq!(ids, (0..=10).map(|n| format!("w-{n}")).collect::<Vec<_>>().iter().map(String::as_str).collect::<Vec<_>>());
        assert!(forgotten.iter().all(|s| s.state == PlanState::Failed && s.message.as_deref().unwrap().starts_with("not taken up")));
        let refused = book.apply_feedback(&mut w, &fb("w-0", 0, StepEvent::Started)).unwrap_err();
        assert!(refused.message.contains("no longer keeps"), "{}", refused.message);
        assert!(book.get("w-0").is_none() && book.get("w-10").is_none());
        assert!(book.get("w-11").is_some());
    }

    /// A plan of one grasp of `target` with `arm`.
    fn grasp_plan(id: &str, target: &str, arm: ArmName) -> PlanMsg {
        let mut p = plan(id);
        p.target = target.into();
        p.steps.retain(|s| s.action == StepAction::Grasp);
        p.steps[0].object = target.into();
        p.steps[0].arm = arm;
        p
    }

    #[test]
    fn a_plan_cannot_start_with_an_arm_that_another_plan_is_executing() {
        let mut w = world();
        let mut book = PlanBook::new("p");
        book.insert(plan("first"), request(), made_on());
        book.insert(grasp_plan("second", "elsewhere", ArmName::Right), request(), made_on());
        book.insert(grasp_plan("other-arm", "elsewhere", ArmName::Left), request(), made_on());
        book.apply_feedback(&mut w, &fb("first", 0, StepEvent::Started)).unwrap();
        let refused = book.apply_feedback(&mut w, &fb("second", 0, StepEvent::Started)).unwrap_err();
        assert_eq!(refused.code, ErrorCode::HandOccupied);
        assert!(refused.message.contains("the right arm, which plan \"first\" is executing"), "{}", refused.message);
        assert_eq!(book.get("second").unwrap().state, PlanState::Ready);
        // The other arm is free to work at the same time.
        book.apply_feedback(&mut w, &fb("other-arm", 0, StepEvent::Started)).unwrap();
        assert_eq!(book.get("other-arm").unwrap().state, PlanState::Executing);
    }

    #[test]
    fn a_grasp_into_a_full_hand_is_refused_at_start_and_never_drops_what_it_holds() {
        let mut w = world();
        let mut book = PlanBook::new("p");
        book.insert(grasp_plan("takes-T", "T", ArmName::Right), request(), made_on());
        book.insert(grasp_plan("takes-1", "1", ArmName::Right), request(), made_on());
        book.apply_feedback(&mut w, &fb("takes-T", 0, StepEvent::Succeeded)).unwrap();
        assert_eq!(w.holding(ArmName::Right), Some("T"));
        // Made while the right hand was empty: it may not start now.
        let refused = book.apply_feedback(&mut w, &fb("takes-1", 0, StepEvent::Started)).unwrap_err();
        assert_eq!(refused.code, ErrorCode::HandOccupied);
        assert!(refused.message.contains("which holds \"T\""), "{}", refused.message);
        // Had it started before the hand filled, its grasp is still not applied over T.
        let mut w = world();
        let mut book = PlanBook::new("p");
        book.insert(grasp_plan("takes-1", "1", ArmName::Right), request(), made_on());
        book.apply_feedback(&mut w, &fb("takes-1", 0, StepEvent::Started)).unwrap();
        w.hold(obj("T", 0.62, -0.2), ArmName::Right, None).unwrap();
        let revision = w.revision();
        let outcome = book.apply_feedback(&mut w, &fb("takes-1", 0, StepEvent::Succeeded)).unwrap();
        assert!(!outcome.world_changed);
        assert!(outcome.warning.as_deref().unwrap().contains("already holds \"T\""), "{:?}", outcome.warning);
        assert_eq!(w.holding(ArmName::Right), Some("T"));
        assert!(w.object("1").is_some(), "the object not grasped stays on the table");
        assert_eq!(w.revision(), revision);
    }

    #[test]
    fn a_failed_step_is_named_by_its_wire_action() {
        let mut w = world();
        let mut book = PlanBook::new("p");
        book.insert(plan("p-1"), request(), made_on());
        let out = book.apply_feedback(&mut w, &fb("p-1", 0, StepEvent::Failed)).unwrap();
        assert_eq!(out.statuses[0].message.as_deref(), Some("step 0 (remove 1) failed: no reason given"));
    }

    /// The first executor to report on a plan claims it: its `executing` status names it,
    /// and another executor's feedback is refused, while unnamed feedback is taken.
    #[test]
    fn the_first_executor_claims_the_plan() {
        let mut w = world();
        let mut book = PlanBook::new("t");
        book.insert(plan("p"), request(), made_on());
        let by = |who: &str, step: usize, event: StepEvent| FeedbackMsg { executor: Some(who.into()), ..fb("p", step, event) };
        let out = book.apply_feedback(&mut w, &by("a", 0, StepEvent::Started)).unwrap();
        assert_eq!((out.statuses[0].state, out.statuses[0].executor.as_deref()), (PlanState::Executing, Some("a")));
        let refused = book.apply_feedback(&mut w, &by("b", 0, StepEvent::Started)).unwrap_err();
        assert_eq!(refused.message, "plan \"p\" is executed by executor \"a\"; feedback from executor \"b\" is refused: one executor runs a plan");
        assert!(book.apply_feedback(&mut w, &by("b", 0, StepEvent::Failed)).is_err(), "nor may another fail it");
        book.apply_feedback(&mut w, &by("a", 0, StepEvent::Started)).unwrap();
        book.apply_feedback(&mut w, &fb("p", 0, StepEvent::Succeeded)).unwrap();
        assert_eq!(book.get("p").unwrap().next_step, 1);
        for (name, says) in [
            ("", "names a blank executor"),
            ("  ", "names a blank executor"),
            (&"x".repeat(129), "has 129 characters; the limit is 128"),
            ("arm\u{200B}1", "contains the invisible character U+200B"),
            ("ca\u{0301}fe", "is not in Unicode normal form C"),
        ] {
            let err = book.apply_feedback(&mut w, &by(name, 1, StepEvent::Started)).unwrap_err();
            assert!(err.message.contains(says) && err.message.contains("executor"), "{name:?}: {}", err.message);
        }
    }

    /// A cancel or feedback naming a superseded plan points to the plan that replaced it
    /// while that one can still be cancelled or executed, following replacements of
    /// replacements, and says so when none can.
    #[test]
    fn refusals_for_superseded_plans_name_the_live_successor() {
        let mut w = world();
        let mut book = PlanBook::new("t");
        for id in ["p", "q", "r"] {
            book.insert(plan(id), request(), made_on());
        }
        book.supersede("p", Some("q"), "moved", 1).unwrap();
        let cancel = |book: &mut PlanBook| book.cancel("p", None, 1).unwrap_err().message;
        assert_eq!(cancel(&mut book), "plan \"p\" is superseded already, by plan \"q\": cancel that one");
        let feedback = book.apply_feedback(&mut w, &fb("p", 0, StepEvent::Started)).unwrap_err().message;
        assert!(feedback.ends_with("its feedback is refused (it is superseded by plan \"q\": execute that one)"), "{feedback}");
        book.supersede("q", Some("r"), "moved again", 1).unwrap();
        assert_eq!(cancel(&mut book), "plan \"p\" is superseded already, by plan \"q\", itself superseded by plan \"r\": cancel that one");
        book.cancel("r", None, 1).unwrap();
        assert_eq!(
            cancel(&mut book),
            "plan \"p\" is superseded already, by plan \"q\", itself superseded by plan \"r\", which is failed: there is nothing to cancel"
        );
    }

    /// Every way a waiting plan leaves `ready` stops the search of its replacement being
    /// made, and nothing else does: not a refused feedback, not another plan's events, and
    /// not the failed-step kind of replacement.
    #[test]
    fn a_waiting_plan_leaving_ready_stops_its_replacements_search() {
        let mut w = world();
        let mut book = PlanBook::new("t");
        // (how the plan leaves `ready`, doing it)
        type Leave<'a> = (&'a str, &'a dyn Fn(&mut PlanBook, &mut WorldModel));
        let leave: [Leave; 5] = [
            ("started", &|b, w| drop(b.apply_feedback(w, &fb("old", 0, StepEvent::Started)).unwrap())),
            ("failed first step", &|b, w| drop(b.apply_feedback(w, &fb("old", 0, StepEvent::Failed)).unwrap())),
            ("cancelled", &|b, _| drop(b.cancel("old", None, 1).unwrap())),
            ("superseded", &|b, _| drop(b.supersede("old", None, "target deleted", 1).unwrap())),
            ("expired", &|b, _| {
                let later = Instant::now() + Duration::from_secs(60);
                assert_eq!(b.expire(Duration::from_secs(30), Duration::ZERO, later, 1).len(), 1);
            }),
        ];
        for (how, leave) in leave {
            book.plans.clear();
            book.insert(plan("old"), request(), made_on());
            // Waiting since later: the expiry takes only "old".
            book.insert_waiting_since(plan("other"), request(), made_on(), Instant::now() + Duration::from_secs(60));
            let (_, replacement) = book.start_plan(Some(Replaces::Waiting("old".into())));
            let (_, replan) = book.start_plan(Some(Replaces::FailedStep("old".into())));
            let (_, unrelated) = book.start_plan(Some(Replaces::Waiting("other".into())));
            assert!(book.apply_feedback(&mut w, &fb("old", 5, StepEvent::Started)).is_err());
            assert!(!replacement.is_set(), "{how}: a refused feedback leaves it");
            leave(&mut book, &mut w);
            assert!(replacement.is_set(), "{how}");
            assert!(!replan.is_set() && !unrelated.is_set(), "{how}");
        }
    }

    #[test]
    fn cancelled_plans_fail_free_their_arms_and_take_no_feedback() {
        let mut w = world();
        let mut book = PlanBook::new("t");
        book.insert(plan("waiting"), request(), made_on());
        let status = book.cancel("waiting", Some("  operator changed their mind "), 3).unwrap();
        assert_eq!((status.state, status.world_revision), (PlanState::Failed, 3));
        assert_eq!(status.message.as_deref(), Some("cancelled: operator changed their mind; it had not started"));
        let err = book.apply_feedback(&mut w, &fb("waiting", 0, StepEvent::Started)).unwrap_err();
        assert!(err.message.contains("is failed"), "{}", err.message);
        // An executing plan stops where it is, and its arms are free again.
        book.insert(plan("running"), request(), made_on());
        book.apply_feedback(&mut w, &fb("running", 0, StepEvent::Succeeded)).unwrap();
        assert!(!book.busy_arms().is_empty());
        let status = book.cancel("running", None, 4).unwrap();
        assert_eq!(
            status.message.as_deref(),
            Some("cancelled on request, after 1 of its 2 steps; the world keeps the effects of the steps reported done")
        );
        assert!(book.busy_arms().is_empty());
        assert!(book.apply_feedback(&mut w, &fb("running", 1, StepEvent::Succeeded)).is_err());
        // Finished and unknown plans have nothing to cancel.
        let again = book.cancel("running", None, 4).unwrap_err();
        assert!(again.message.contains("is cancelled already; there is nothing to cancel"), "{}", again.message);
        // A plan being made is cancelled before it is recorded; then it is gone for good.
        let coming = book.next_id();
        let status = book.cancel(&coming, Some("wrong bottle"), 5).unwrap();
        assert_eq!(status.message.as_deref(), Some("cancelled: wrong bottle, while it was being made: it will not be published"));
        let again = book.cancel(&coming, None, 5).unwrap_err();
        assert!(again.message.contains("is cancelled already, while it is being made"), "{}", again.message);
        assert_eq!(book.made(&coming), Some(status));
        assert!(book.cancel(&coming, None, 5).is_err());
        let plain = book.next_id();
        assert_eq!(book.made(&plain), None);
        // A failed step's replan is withdrawn by a cancel of the failed plan.
        book.insert(plan("broken"), request(), made_on());
        let failure = book.apply_feedback(&mut w, &fb("broken", 0, StepEvent::Failed)).unwrap();
        assert!(failure.replan.is_some());
        assert!(!book.is_cancelled("broken"));
        let status = book.cancel("broken", None, 6).unwrap();
        assert!(status.message.unwrap().contains("the replan being made for it is withdrawn"));
        assert!(book.is_cancelled("broken"));
        // Without a replan on the way, a failed plan has nothing to cancel.
        book.insert(plan("failed"), request(), made_on());
        book.apply_feedback(&mut w, &fb("failed", 0, StepEvent::Failed)).unwrap();
        book.replan_ended("failed");
        let err = book.cancel("failed", None, 6).unwrap_err();
        assert!(err.message.contains("is failed already; there is nothing to cancel"), "{}", err.message);
        let unknown = book.cancel("nope", None, 4).unwrap_err();
        assert!(unknown.message.contains("there is no plan \"nope\" to cancel"), "{}", unknown.message);
    }

    #[test]
    fn ready_plans_nobody_starts_expire_and_take_no_feedback() {
        let mut w = world();
        let mut book = PlanBook::new("p");
        book.insert(plan("waiting"), request(), made_on());
        book.insert(plan("running"), request(), made_on());
        book.apply_feedback(&mut w, &fb("running", 0, StepEvent::Started)).unwrap();
        let timeout = Duration::from_secs(600);
        let never = Duration::ZERO;
        assert!(book.expire(timeout, never, Instant::now(), 1).is_empty(), "not yet");
        let later = Instant::now() + Duration::from_secs(601);
        let expired = book.expire(timeout, never, later, 7);
        assert_eq!(expired.len(), 1);
        assert_eq!((expired[0].plan_id.as_str(), expired[0].state, expired[0].world_revision), ("waiting", PlanState::Failed, 7));
        assert!(expired[0].message.as_deref().unwrap().contains("within 600 s"), "{:?}", expired[0].message);
        assert_eq!(book.get("running").unwrap().state, PlanState::Executing, "a started plan does not expire as a waiting one");
        assert!(book.expire(timeout, never, later, 7).is_empty(), "once");
        // An executor that went silent frees its plan's arm.
        let expired = book.expire(timeout, Duration::from_secs(300), later, 7);
        assert_eq!((expired[0].plan_id.as_str(), expired[0].state), ("running", PlanState::Failed));
        assert!(expired[0].message.as_deref().unwrap().starts_with("the executor went silent: no feedback for 300 s"));
        assert!(expired[0].message.as_deref().unwrap().contains(", with 0 of its 2 steps reported done;"), "{:?}", expired[0].message);
        let refused = book.apply_feedback(&mut w, &fb("waiting", 0, StepEvent::Started)).unwrap_err();
        assert!(refused.message.contains("is failed"), "{}", refused.message);
    }

    #[test]
    fn two_plans_never_take_one_object_with_two_hands() {
        let mut w = world();
        let mut book = PlanBook::new("p");
        book.insert(grasp_plan("right", "T", ArmName::Right), request(), made_on());
        book.insert(grasp_plan("left", "T", ArmName::Left), request(), made_on());
        book.apply_feedback(&mut w, &fb("right", 0, StepEvent::Started)).unwrap();
        let refused = book.apply_feedback(&mut w, &fb("left", 0, StepEvent::Started)).unwrap_err();
        assert_eq!(refused.code, ErrorCode::HandOccupied);
        assert!(refused.message.contains("acts on \"T\", which plan \"right\" is executing on"), "{}", refused.message);
        // Both started before either grasped (an executor that ignores refusals): the second
        // grasp does not move the object from one hand to the other.
        let mut w = world();
        let mut book = PlanBook::new("p");
        book.insert(grasp_plan("left", "T", ArmName::Left), request(), made_on());
        book.apply_feedback(&mut w, &fb("left", 0, StepEvent::Started)).unwrap();
        w.attach("T", ArmName::Right, None).unwrap();
        let outcome = book.apply_feedback(&mut w, &fb("left", 0, StepEvent::Succeeded)).unwrap();
        assert!(outcome.warning.as_deref().unwrap().contains("is in the right hand already"), "{:?}", outcome.warning);
        assert_eq!((w.hand_holding("T"), w.holding(ArmName::Left)), (Some(ArmName::Right), None));
    }

    #[test]
    fn plans_never_published_are_told_as_such() {
        let mut book = PlanBook::new("w");
        let id = book.next_id();
        let cancel = book.cancel(&id, Some("wrong cup"), 3).unwrap();
        let last = book.made(&id).unwrap();
        book.never_published(last);
        assert_eq!(cancel.state, PlanState::Failed);
        let again = book.cancel(&id, None, 3).unwrap_err();
        assert_eq!(
            again.message,
            "there is nothing to cancel: plan \"w-1\" was never published; its last status was failed: \"cancelled: wrong cup, while it was being made: it will not be published\""
        );
        let mut w = WorldModel::new("justin", 10);
        let refused = book.apply_feedback(&mut w, &fb("w-1", 0, StepEvent::Started)).unwrap_err();
        assert!(refused.message.starts_with("feedback names a plan that is not to be executed: plan \"w-1\" was never published"), "{}", refused.message);
        let unknown = book.cancel("w-9", None, 3).unwrap_err();
        assert!(unknown.message.ends_with("this daemon did not make it or no longer keeps it (it keeps the newest 256)"), "{}", unknown.message);
        // Feedback for a plan still being made is told so.
        let making = book.next_id();
        let early = book.apply_feedback(&mut w, &fb(&making, 0, StepEvent::Started)).unwrap_err();
        assert!(early.message.contains("which is still being made"), "{}", early.message);
        // The book remembers the newest ones only.
        for n in 0..MAX_KEPT_PLANS {
            book.never_published(failed(&format!("x-{n}"), 3, "no plan".into()));
        }
        assert!(book.cancel("w-1", None, 3).unwrap_err().message.contains("did not make it"));
        assert!(book.cancel("x-0", None, 3).unwrap_err().message.contains("was never published"));
    }
}
