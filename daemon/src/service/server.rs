//! The Zenoh side: declares the subscribers, queryables and liveliness token of the key table,
//! turns samples and queries into world changes and plans, and shuts down gracefully.
//!
//! Concurrency: the world and the plan book sit behind one `std::sync::Mutex` held only for
//! short, non-blocking sections (never across an `.await`, never while planning). Planning and
//! ranking run in `spawn_blocking` under a semaphore of `limits.planning_concurrency` permits,
//! a permit per thread: a plan waits for one, and takes the others that are free as threads
//! for its search, so that a lone command uses every permitted core and a busy daemon plans
//! one command per core. At most `limits.max_pending_requests` commands and explain requests
//! are taken on at once (see `admission`); more are refused at once.
//! Every spawned piece of work is tracked so that shutdown can wait for it.

use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use clearway_proto::{
    CancelMsg, ErrorCode, ErrorMsg, ExplainReply, ExplainRequest, FeedbackMsg, Keys, ObjectMsg, ParsedKey, PlanMsg, PlanOutcome,
    PlanState, PlanStatusMsg, RejectionMsg, SceneMsg, StepEvent, StepMsg, WorldMsg,
};
use serde::Serialize;
use tokio::sync::Semaphore;
use tokio::task::JoinSet;
use tracing::{debug, error, info, warn};
use zenoh::bytes::{Encoding, ZBytes};
use zenoh::qos::CongestionControl;
use zenoh::query::Query;
use zenoh::sample::{Sample, SampleKind};
use zenoh::Session;

use super::admission::{Admission, Admitted};
use super::backend::{PlanRequest, PlanningBackend};
use super::categories::Kinds;
use super::command::{decode_command, plan_request, refresh_request};
use super::config::Config;
use super::demo::plan_table;
use super::error::ServiceError;
use super::first_feasible::plan_first_feasible;
use super::hold::hold_of;
use super::invalidation::is_invalidated;
use super::payload::{bounded, bounded_error, decode_json, encode_json};
use super::plan_book::{failed, status, PlanBook, Replaces};
use super::resolve::{describe_objects, in_hand};
use super::world_model::WorldModel;
use super::zenoh_config::zenoh_config;
use crate::planner::planning::MAX_SEARCH_THREADS;

/// How long the demo waits for its own command's reply.
const DEMO_TIMEOUT: Duration = Duration::from_secs(300);
/// How often an empty world asks perception for its scene after start (see
/// `Shared::keep_asking_for_the_scene`).
const REFILL_PERIOD: Duration = Duration::from_millis(500);

type Task = Pin<Box<dyn Future<Output = ()> + Send + 'static>>;

struct State {
    world: WorldModel,
    plans: PlanBook,
}

struct Shared {
    session: Session,
    keys: Keys,
    config: Config,
    /// The kinds of object commands are read with (built-in and `commands.kinds`).
    kinds: Arc<Kinds>,
    backend: Arc<dyn PlanningBackend>,
    planning: Semaphore,
    /// Commands and explain requests taken on (`limits.max_pending_requests`).
    admission: Admission,
    state: Mutex<State>,
    tasks: Mutex<JoinSet<()>>,
}

/// Why the replacement of plan `old_id` is withdrawn: that plan left `ready` (as `state`)
/// while the replacement was planned.
fn withdrawal(old_id: &str, state: PlanState) -> String {
    match state {
        PlanState::Executing | PlanState::Done => format!("withdrawn: plan {old_id}, which it was to replace, started executing"),
        state => format!("withdrawn: plan {old_id}, which it was to replace, is {} now", state.as_str()),
    }
}

/// Why the replan of plan `old_id`'s failed step is withdrawn: that plan was cancelled.
fn withdrawal_for_cancel(old_id: &str) -> String {
    format!("withdrawn: plan {old_id}, whose failed step it was to replan, was cancelled")
}

/// The status of plan `plan_id`, withdrawn (for `why`) before it was published: superseded
/// by plan `old_id`, which it was to replace.
fn withdrawn_status(plan_id: &str, old_id: &str, why: String, revision: u64) -> PlanStatusMsg {
    PlanStatusMsg { superseded_by: Some(old_id.to_owned()), message: Some(why), ..status(plan_id, PlanState::Superseded, revision) }
}

/// The answer to the command of plan `plan_id`, cancelled (by `cancel`) while it was made.
fn cancelled_while_made(plan_id: &str, cancel: PlanStatusMsg) -> ErrorMsg {
    ErrorMsg { code: ErrorCode::Cancelled, message: format!("plan {plan_id}: {}", cancel.message.unwrap_or_default()) }
}

/// What a plan being made replaces, for [`Shared::make_plan_replacing`].
#[derive(Debug, Clone, Copy)]
enum Replacing<'a> {
    /// Nothing: a command's first plan.
    Nothing,
    /// A waiting plan that a world change made stale.
    Waiting(&'a str),
    /// A plan whose step failed.
    FailedStep(&'a str),
}

/// The ids of `ids` that `other` lacks, at most 10 of them, then how many more: for log
/// lines, which a world of 1000 objects must not flood. Both are sorted (the world keeps its
/// objects by id), so one walk over the two finds them.
fn id_difference(ids: &[&str], other: &[&str]) -> Vec<String> {
    let mut rest = other.iter().peekable();
    let mut missing: Vec<String> = Vec::new();
    for &id in ids {
        while rest.next_if(|&&o| o < id).is_some() {}
        if rest.peek() != Some(&&id) {
            missing.push(id.to_owned());
        }
    }
    if missing.len() > 10 {
        let more = missing.len() - 10;
        missing.truncate(10);
        missing.push(format!("and {more} more"));
    }
    missing
}

fn internal(message: String) -> ErrorMsg {
    ErrorMsg { code: ErrorCode::Internal, message }
}

/// A plan-id prefix unique per daemon start, so ids of a restarted daemon do not collide.
fn plan_id_prefix() -> String {
    let millis = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_millis())
        .unwrap_or_default();
    format!("p{millis:x}{:x}", std::process::id())
}

/// What a refused put was about, for its rejection: the plan and the executor it named.
#[derive(Debug, Default, Clone, Copy)]
struct Refused<'a> {
    plan_id: Option<&'a str>,
    executor: Option<&'a str>,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic while holding the lock cannot leave the world half-changed (every mutation
        // validates first), so a poisoned lock is still consistent.
        self.state.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn spawn(self: &Arc<Self>, task: Task) {
        let mut tasks = self.tasks.lock().unwrap_or_else(|p| p.into_inner());
        // A JoinSet keeps every finished task until it is joined: reap them here, or a
        // long-running daemon grows by one entry per command.
        while let Some(done) = tasks.try_join_next() {
            if let Err(e) = done {
                error!("a service task failed: {e}");
            }
        }
        tasks.spawn(task);
    }

    /// Waits until every tracked task, including those spawned meanwhile, has finished.
    async fn drain(&self) {
        loop {
            let mut set = std::mem::take(&mut *self.tasks.lock().unwrap_or_else(|p| p.into_inner()));
            if set.is_empty() {
                return;
            }
            while let Some(done) = set.join_next().await {
                if let Err(e) = done {
                    error!("a service task failed: {e}");
                }
            }
        }
    }

    async fn publish<T: Serialize>(&self, key: &str, message: &T) {
        self.publish_payload(key, ZBytes::from(encode_json(message))).await;
    }

    /// Publishes a message already encoded: a plan is encoded once (some 50 kB of JSON) for
    /// both its publication and the reply to the command.
    async fn publish_payload(&self, key: &str, payload: ZBytes) {
        let put = self
            .session
            .put(key, payload)
            .encoding(Encoding::APPLICATION_JSON)
            .congestion_control(CongestionControl::Block);
        if let Err(e) = put.await {
            error!("publishing on {key} failed: {e}");
        }
    }

    async fn publish_status(&self, message: &PlanStatusMsg) {
        match self.keys.plan_status(&message.plan_id) {
            Ok(key) => {
                debug!(plan = %message.plan_id, state = ?message.state, "plan status");
                // A failed step's message is the executor's own words.
                let message = PlanStatusMsg { message: message.message.as_deref().map(bounded), ..message.clone() };
                self.publish(&key, &message).await;
            }
            Err(e) => error!("{e}"),
        }
    }

    async fn reject(&self, key: &str, error: ErrorMsg) {
        self.reject_about(key, error, &Refused::default()).await;
    }

    /// [`Self::reject`] for a put about a plan (feedback, a cancel): the rejection names the
    /// plan and the executor, so that each executor can tell its refusals from the others'.
    async fn reject_about(&self, key: &str, error: ErrorMsg, about: &Refused<'_>) {
        let (key, error) = (bounded(key), bounded_error(error));
        warn!(key, plan = about.plan_id, executor = about.executor, code = ?error.code, "refused: {}", error.message);
        let (plan_id, executor) = (about.plan_id.map(bounded), about.executor.map(bounded));
        self.publish(&self.keys.rejected(), &RejectionMsg { key, error, plan_id, executor }).await;
    }

    /// Runs `work` on the blocking pool under a planning permit.
    async fn blocking<R: Send + 'static>(
        &self,
        work: impl FnOnce(&dyn PlanningBackend) -> Result<R, ErrorMsg> + Send + 'static,
    ) -> Result<R, ErrorMsg> {
        self.blocking_threaded(false, move |backend, _| work(backend)).await
    }

    /// [`Self::blocking`] for work that can use several threads: after its permit it takes
    /// every other one that is free without waiting (when `more_threads`, up to
    /// [`MAX_SEARCH_THREADS`]), and `work` gets the number of permits held.
    async fn blocking_threaded<R: Send + 'static>(
        &self,
        more_threads: bool,
        work: impl FnOnce(&dyn PlanningBackend, usize) -> Result<R, ErrorMsg> + Send + 'static,
    ) -> Result<R, ErrorMsg> {
        let unavailable = || ErrorMsg { code: ErrorCode::Unavailable, message: "the daemon is shutting down".into() };
        let mut permit = self.planning.acquire().await.map_err(|_| unavailable())?;
        if more_threads {
            while permit.num_permits() < MAX_SEARCH_THREADS {
                let Ok(more) = self.planning.try_acquire() else { break };
                permit.merge(more);
            }
        }
        let threads = permit.num_permits();
        let backend = Arc::clone(&self.backend);
        let result = tokio::task::spawn_blocking(move || work(backend.as_ref(), threads))
            .await
            .map_err(|e| internal(format!("the planner stopped unexpectedly: {e}")))?;
        drop(permit);
        result
    }

    /// Plans `request` on `snapshot` under a new id, publishes the plan and its status, and
    /// schedules a replan when the world changed meanwhile in a way that invalidates it; the
    /// plan comes back as the payload it was published with.
    async fn make_plan(self: &Arc<Self>, request: PlanRequest, snapshot: WorldMsg) -> Result<ZBytes, ErrorMsg> {
        let made = self.make_plan_replacing(request, snapshot, Replacing::Nothing).await?;
        Ok(made.expect("a plan that replaces nothing is always published").1)
    }

    /// [`Self::make_plan`] for a replacement: of a waiting plan, withdrawn when that plan has
    /// started executing by the time the new one is ready (otherwise an executor would run
    /// both plans for one command); or of a failed plan, withdrawn when that plan was
    /// cancelled meanwhile. A withdrawn plan is never published (its status says superseded
    /// by the old plan) and this returns none. A published plan comes back with the payload
    /// it was published with. A plan cancelled while it was made is an error
    /// ([`ErrorCode::Cancelled`]), and is neither recorded nor published.
    async fn make_plan_replacing(
        self: &Arc<Self>,
        request: PlanRequest,
        snapshot: WorldMsg,
        replacing: Replacing<'_>,
    ) -> Result<Option<(PlanMsg, ZBytes)>, ErrorMsg> {
        let replaces = match replacing {
            Replacing::Nothing => None,
            Replacing::Waiting(old) => Some(Replaces::Waiting(old.to_owned())),
            Replacing::FailedStep(old) => Some(Replaces::FailedStep(old.to_owned())),
        };
        let (plan_id, stop) = self.lock().plans.start_plan(replaces);
        self.publish_status(&status(&plan_id, PlanState::Planning, snapshot.revision)).await;
        let world = Arc::new(snapshot);
        let started = std::time::Instant::now();
        let result = {
            let world = Arc::clone(&world);
            // A cancel stops the search: the permits go to the next command at once.
            self.blocking_threaded(true, move |backend, threads| plan_first_feasible(backend, &world, request, threads, &stop)).await
        };
        let planning_ms = started.elapsed().as_secs_f64() * 1e3;
        let (mut plan, request) = match result {
            Ok(planned) => planned,
            Err(e) => {
                let (cancel, withdrawn) = {
                    let mut st = self.lock();
                    let cancel = st.plans.made(&plan_id);
                    // A failed step's replan whose failed plan was cancelled, or a waiting plan's
                    // replacement when that plan left `ready`: its search stopped, and it is
                    // withdrawn as it would be when made.
                    let withdrawn = match replacing {
                        _ if cancel.is_some() => None,
                        Replacing::FailedStep(old) if st.plans.is_cancelled(old) => {
                            Some(withdrawn_status(&plan_id, old, withdrawal_for_cancel(old), st.world.revision()))
                        }
                        Replacing::Waiting(old) if !st.plans.is_ready(old) => {
                            let state = st.plans.get(old).map_or(PlanState::Superseded, |r| r.state);
                            Some(withdrawn_status(&plan_id, old, withdrawal(old, state), st.world.revision()))
                        }
                        _ => None,
                    };
                    let last = withdrawn.clone().or_else(|| cancel.clone()).unwrap_or_else(|| failed(&plan_id, world.revision, e.message.clone()));
                    st.plans.never_published(last);
                    (cancel, withdrawn)
                };
                if let Some(withdrawn) = withdrawn {
                    warn!(plan = %plan_id, "{}", withdrawn.message.as_deref().unwrap_or_default());
                    self.publish_status(&withdrawn).await;
                    return Ok(None);
                }
                return Err(match cancel {
                    // Its status is out already (the cancel's own answer).
                    Some(cancel) => {
                        info!(plan = %plan_id, "cancelled while it was made: its search stopped, not published");
                        cancelled_while_made(&plan_id, cancel)
                    }
                    None => {
                        self.publish_status(&failed(&plan_id, world.revision, e.message.clone())).await;
                        e
                    }
                });
            }
        };
        plan.plan_id = plan_id.clone();
        plan.world_revision = world.revision;
        plan.alternatives = request.alternatives.clone();
        let rules = self.config.replan.staleness();
        // Withdrawn, or recorded: under one lock, so that the old plan cannot start in between.
        let recorded = {
            let mut st = self.lock();
            if let Some(cancel) = st.plans.made(&plan_id) {
                st.plans.never_published(cancel.clone());
                drop(st);
                info!(plan = %plan_id, "cancelled while it was made: not published");
                return Err(cancelled_while_made(&plan_id, cancel));
            }
            // A replacement for a world change waits since its predecessor's command; it is
            // withdrawn when the predecessor left `ready` (a forgotten one counts as superseded).
            // A replan after a failed step is withdrawn when that plan was cancelled.
            let revision = st.world.revision();
            let waiting_since = match replacing {
                Replacing::Nothing => Ok(std::time::Instant::now()),
                Replacing::Waiting(old) => match st.plans.get(old) {
                    Some(r) if r.state == PlanState::Ready => Ok(r.waiting_since()),
                    r => Err((old.to_owned(), withdrawal(old, r.map_or(PlanState::Superseded, |r| r.state)), revision)),
                },
                Replacing::FailedStep(old) if st.plans.is_cancelled(old) => Err((old.to_owned(), withdrawal_for_cancel(old), revision)),
                Replacing::FailedStep(_) => Ok(std::time::Instant::now()),
            };
            let waiting_since = waiting_since.map_err(|(old_id, why, revision)| {
                warn!(plan = %old_id, replacement = %plan_id, "{why}");
                let message = withdrawn_status(&plan_id, &old_id, why, revision);
                st.plans.never_published(message.clone());
                message
            });
            waiting_since.map(|since| {
                let recorded = st.plans.insert_waiting_since(plan.clone(), request, Arc::clone(&world), since);
                let current = st.world.snapshot();
                let stale =
                    recorded.state == PlanState::Ready && current.revision != world.revision && is_invalidated(&plan, &world, &current, &rules);
                (recorded, stale, current.revision)
            })
        };
        let (recorded, stale, revision) = match recorded {
            Ok(recorded) => recorded,
            Err(withdrawn) => {
                self.publish_status(&withdrawn).await;
                return Ok(None);
            }
        };
        for message in &recorded.forgotten {
            self.publish_status(message).await;
        }
        let state = recorded.state;
        // The status goes out before the plan: an executor acts on the plan at once, and every
        // status its feedback causes (executing, failed, superseded) must come after `ready`.
        let mut ready = status(&plan_id, state, revision);
        if plan.status == PlanOutcome::Infeasible {
            ready.message = plan.reason.as_ref().map(|r| r.message.clone());
        }
        self.publish_status(&ready).await;
        let payload = ZBytes::from(encode_json(&plan));
        match self.keys.plan(&plan_id) {
            Ok(key) => self.publish_payload(&key, payload.clone()).await,
            Err(e) => error!("{e}"),
        }
        info!(plan = %plan_id, target = %plan.target, steps = plan.steps.len(), state = ?state, revision = world.revision, planning_ms = format_args!("{planning_ms:.2}"), "plan published");
        if stale {
            self.spawn_replace(plan_id, "the world changed while it was planned".into(), true);
        }
        Ok(Some((plan, payload)))
    }

    fn spawn_replace(self: &Arc<Self>, old_id: String, reason: String, invalidated: bool) {
        let me = Arc::clone(self);
        self.spawn(Box::pin(async move { me.replace_plan(old_id, reason, invalidated).await }));
    }

    /// Replans the request of plan `old_id` on the current world and supersedes it.
    /// `invalidated`: the old plan is waiting and a world change made it stale (else: a step
    /// of it failed). A stale plan is replanned once at a time: changes that arrive while its
    /// replacement is planned are caught by the replacement's own staleness check.
    async fn replace_plan(self: Arc<Self>, old_id: String, reason: String, invalidated: bool) {
        if invalidated && !self.lock().plans.begin_replan(&old_id) {
            debug!(plan = %old_id, "already being replanned: {reason}");
            return;
        }
        self.replace_plan_now(old_id.clone(), reason, invalidated).await;
        if invalidated {
            self.lock().plans.end_replan(&old_id);
        }
    }

    async fn replace_plan_now(self: &Arc<Self>, old_id: String, reason: String, invalidated: bool) {
        let (request, snapshot, busy) = {
            let st = self.lock();
            let Some(record) = st.plans.get(&old_id) else { return };
            if invalidated && record.state != PlanState::Ready {
                return;
            }
            (record.request.clone(), st.world.snapshot(), st.plans.busy_arms())
        };
        let refreshed = {
            let snapshot = snapshot.clone();
            self.blocking(move |backend| refresh_request(&request, &snapshot, &busy, backend)).await
        };
        let outcome = match refreshed {
            Err(e) => Err(e),
            Ok(request) => {
                info!(plan = %old_id, target = %request.target, "replanning: {reason}");
                let replacing = if invalidated { Replacing::Waiting(&old_id) } else { Replacing::FailedStep(&old_id) };
                match self.make_plan_replacing(request, snapshot, replacing).await {
                    Ok(Some((plan, _))) => Ok(plan.plan_id),
                    // Withdrawn: the old plan is being executed and stays.
                    Ok(None) => return,
                    Err(e) => Err(e),
                }
            }
        };
        let settled = {
            let mut st = self.lock();
            let revision = st.world.revision();
            let cancelled = !invalidated && st.plans.is_cancelled(&old_id);
            if !invalidated {
                st.plans.replan_ended(&old_id);
            }
            match &outcome {
                Ok(new_id) => {
                    let old_state = st.plans.get(&old_id).map_or(PlanState::Superseded, |r| r.state);
                    if invalidated && old_state != PlanState::Ready {
                        // It left `ready` just after the replacement was published: withdraw that.
                        warn!(plan = %old_id, replacement = %new_id, "the plan is {} now; its replacement is withdrawn", old_state.as_str());
                        st.plans.supersede(new_id, Some(&old_id), &withdrawal(&old_id, old_state), revision)
                    } else if cancelled {
                        // Cancelled just after the replan was published: withdraw that.
                        let why = withdrawal_for_cancel(&old_id);
                        warn!(plan = %old_id, replacement = %new_id, "{why}");
                        st.plans.supersede(new_id, Some(&old_id), &why, revision)
                    } else {
                        st.plans.supersede(&old_id, Some(new_id), &reason, revision)
                    }
                }
                Err(e) if invalidated => match st.plans.get(&old_id).map(|r| r.state) {
                    Some(PlanState::Ready) => st.plans.supersede(&old_id, None, &format!("{reason}; no new plan: {}", e.message), revision),
                    // It left `ready` meanwhile (started, finished, cancelled, expired): it
                    // needs no replacement, and what it is now stands.
                    state => {
                        info!(
                            plan = %old_id,
                            "no replacement after the world change ({}), and none is needed: the plan is {} now",
                            bounded(&e.message),
                            state.map_or("forgotten", PlanState::as_str)
                        );
                        None
                    }
                },
                Err(e) if cancelled => {
                    info!(plan = %old_id, "no replan after the failure, which the cancel withdrew anyway: {}", bounded(&e.message));
                    None
                }
                Err(e) => {
                    // Told on the failed plan's status too: the commander waits for a replan
                    // that will not come.
                    warn!(plan = %old_id, "no replan after the failure: {}", bounded(&e.message));
                    Some(failed(&old_id, revision, format!("no replan after the failed step: {}", e.message)))
                }
            }
        };
        if let Some(message) = settled {
            self.publish_status(&message).await;
        }
    }

    /// Fails the plans waited for too long (see [`PlanBook::expire`]).
    async fn expire_plans(&self, ready_timeout: Duration, silence_timeout: Duration) {
        let expired = {
            let mut st = self.lock();
            let revision = st.world.revision();
            st.plans.expire(ready_timeout, silence_timeout, std::time::Instant::now(), revision)
        };
        for message in &expired {
            info!(plan = %message.plan_id, "{}", message.message.as_deref().unwrap_or("expired"));
            self.publish_status(message).await;
        }
    }

    /// A command, from a get or a put, to a published plan.
    /// A slot for one more command or explain request (`what`), or `unavailable` when the
    /// limit is taken.
    fn admit(&self, what: &str) -> Result<Admitted<'_>, ErrorMsg> {
        self.admission.admit().ok_or_else(|| ErrorMsg {
            code: ErrorCode::Unavailable,
            message: format!(
                "the daemon is answering {} commands and explain requests already (limits.max_pending_requests): send this {what} again once one is answered",
                self.admission.limit()
            ),
        })
    }

    async fn handle_command(self: &Arc<Self>, bytes: Vec<u8>) -> Result<ZBytes, ErrorMsg> {
        let _admitted = self.admit("command")?;
        let input = decode_command(&bytes, self.config.limits.max_payload_bytes, &self.kinds)?;
        let (snapshot, busy) = {
            let st = self.lock();
            (st.world.snapshot(), st.plans.busy_arms())
        };
        let request = {
            let snapshot = snapshot.clone();
            self.blocking(move |backend| plan_request(&input, &snapshot, &busy, backend)).await?
        };
        self.make_plan(request, snapshot).await
    }

    /// A cancel on `key` (`plans/{plan_id}/cancel`) with `bytes` (a [`CancelMsg`], or
    /// nothing): the plan's new status, published, or why it cannot be cancelled.
    async fn handle_cancel(self: &Arc<Self>, key: &str, bytes: &[u8]) -> Result<PlanStatusMsg, ErrorMsg> {
        let plan_id = match self.keys.parse(key) {
            Ok(ParsedKey::PlanCancel(plan_id)) => plan_id,
            // A wildcard ("plans/*/cancel") would cancel every plan at once: a cancel names one.
            _ => {
                return Err(ErrorMsg {
                    code: ErrorCode::InvalidValue,
                    message: format!(
                        "a cancel names one plan of one robot, without wildcards: send it to {:?}, not to {key:?}",
                        self.keys.plan_cancel("{plan_id}").unwrap_or_default()
                    ),
                })
            }
        };
        let request: CancelMsg = if bytes.iter().all(u8::is_ascii_whitespace) {
            CancelMsg::default()
        } else {
            decode_json(bytes, self.config.limits.max_payload_bytes, "cancel")?
        };
        // The reason goes into the reply, the status and the log: cut like every message.
        let reason = request.reason.as_deref().map(bounded);
        let message = {
            let mut st = self.lock();
            let revision = st.world.revision();
            st.plans.cancel(&plan_id, reason.as_deref(), revision)?
        };
        info!(plan = %plan_id, "{}", bounded(message.message.as_deref().unwrap_or_default()));
        self.publish_status(&message).await;
        Ok(message)
    }

    async fn handle_explain(self: &Arc<Self>, bytes: Vec<u8>) -> Result<ExplainReply, ErrorMsg> {
        let _admitted = self.admit("explain request")?;
        let request: ExplainRequest = decode_json(&bytes, self.config.limits.max_payload_bytes, "explain request")?;
        let snapshot = self.lock().world.snapshot();
        if !snapshot.objects.iter().any(|o| o.id == request.object) {
            return Err(ErrorMsg {
                code: ErrorCode::UnknownObject,
                message: match in_hand(&snapshot, &request.object) {
                    // Explained on the table only: a held object has no approach sectors.
                    Some(held) => format!("{held}, not on the table; the table has: {}", describe_objects(&snapshot)),
                    None => format!("no object {:?} on the table; the table has: {}", request.object, describe_objects(&snapshot)),
                },
            });
        }
        self.blocking(move |backend| backend.explain(&snapshot, &request)).await
    }

    /// A perception sample: returns the waiting plans it invalidates.
    fn ingest(&self, parsed: &ParsedKey, sample: &Sample) -> Result<Vec<String>, ErrorMsg> {
        let max = self.config.limits.max_payload_bytes;
        let bytes = sample.payload().to_bytes();
        let rules = self.config.replan.staleness();
        // `seq` and `stamp` are a scene's own, echoed in the log line.
        let apply = |change: &dyn Fn(&mut WorldModel) -> Result<u64, ErrorMsg>, seq: Option<u64>, stamp: Option<f64>| -> Result<Vec<String>, ErrorMsg> {
            let mut st = self.lock();
            let before: Vec<String> = st.world.objects().map(|o| o.id.clone()).collect();
            let revision = change(&mut st.world)?;
            let after = st.world.snapshot();
            // A camera sends the same objects many times a second: an update that only moves
            // or reshapes them is logged at debug level, one that adds or removes objects at
            // info level, with them named.
            let now: Vec<&str> = after.objects.iter().map(|o| o.id.as_str()).collect();
            let was: Vec<&str> = before.iter().map(String::as_str).collect();
            let (added, removed) = (id_difference(&now, &was), id_difference(&was, &now));
            if added.is_empty() && removed.is_empty() {
                debug!(key = %sample.key_expr(), revision, objects = after.objects.len(), seq, stamp, "world updated");
            } else {
                info!(key = %sample.key_expr(), revision, objects = after.objects.len(), added = %added.join(" "), removed = %removed.join(" "), seq, stamp, "world updated");
            }
            Ok(st.plans.invalidated(&after, &rules))
        };
        match (parsed, sample.kind()) {
            (ParsedKey::Scene, SampleKind::Put) => {
                let scene = self.valid_scene(sample)?;
                // A late frame keeps what executed steps did, and what per-object updates told,
                // since it was captured. A kept object that would then collide with what the
                // frame shows (perception saw an object where a step put one), or stand off the
                // frame's table, takes the frame's word instead, and so on until none does (an
                // object taking the frame's word may land on another kept one); the others,
                // and what the hands hold, keep theirs.
                let replace = |w: &mut WorldModel| {
                    let mut kept = w.kept_against(&scene);
                    if kept.is_empty() {
                        return w.replace(scene.clone());
                    }
                    // Refused (out of order), or taken as perceived: from the world as it was.
                    let before = w.clone();
                    let table = scene.table.clone().unwrap_or_else(super::world_model::default_table);
                    loop {
                        let clashing: Vec<String> = kept
                            .keys()
                            .filter(|id| {
                                w.object(id).is_some_and(|placed| {
                                    let mut others = scene.objects.iter().filter(|o| !kept.contains_key(&o.id));
                                    self.backend.validate_object(placed, &table, &mut others).is_err()
                                })
                            })
                            .cloned()
                            .collect();
                        if clashing.is_empty() {
                            break;
                        }
                        for id in clashing {
                            warn!(object = %id, "the late scene shows something where the world has this object now: the scene's word is taken for it");
                            w.forget_newer(&id);
                            kept.remove(&id);
                        }
                    }
                    let revision = match w.replace(scene.clone()) {
                        Ok(revision) => revision,
                        Err(e) => {
                            w.roll_back_to(before);
                            return Err(e);
                        }
                    };
                    match self.backend.validate_world(&w.snapshot()) {
                        Ok(()) => Ok(revision),
                        Err(e) => {
                            warn!("the late scene is taken as perceived, without the later steps and updates of the objects it lists: {}", bounded(&e.message));
                            w.roll_back_to(before);
                            w.replace_as_perceived(scene.clone())
                        }
                    }
                };
                apply(&replace, scene.seq, scene.stamp)
            }
            (ParsedKey::Scene, SampleKind::Delete) => Err(ErrorMsg {
                code: ErrorCode::InvalidValue,
                message: "a scene cannot be deleted; put an empty scene {\"objects\": []} instead".into(),
            }),
            (ParsedKey::Object(id), SampleKind::Put) => {
                let object: ObjectMsg = decode_json(&bytes, max, "object")?;
                if object.id != *id {
                    return Err(ErrorMsg {
                        code: ErrorCode::InvalidValue,
                        message: format!("the object's id {:?} differs from the key's {id:?}", object.id),
                    });
                }
                // Checked for its order and against the world's table, under the lock that the
                // upsert takes.
                let upsert = |w: &mut WorldModel| {
                    w.check_update_order(&object)?;
                    self.backend.validate_object(&object, w.table(), &mut w.objects())?;
                    w.upsert(object.clone())
                };
                apply(&upsert, None, None)
            }
            (ParsedKey::Object(id), SampleKind::Delete) => apply(&|w| w.delete(id), None, None),
            _ => Err(ErrorMsg { code: ErrorCode::InvalidValue, message: "not a perception key".into() }),
        }
    }

    async fn handle_feedback(self: &Arc<Self>, sample: Sample) {
        let key = sample.key_expr().as_str().to_owned();
        if sample.kind() == SampleKind::Delete {
            let error = ErrorMsg {
                code: ErrorCode::MalformedPayload,
                message: "a delete on executor feedback means nothing; put {\"plan_id\", \"step\", \"event\"}".into(),
            };
            return self.reject(&key, error).await;
        }
        let feedback: FeedbackMsg = match decode_json(&sample.payload().to_bytes(), self.config.limits.max_payload_bytes, "feedback") {
            Ok(f) => f,
            Err(e) => return self.reject(&key, e).await,
        };
        let about = Refused { plan_id: Some(&feedback.plan_id), executor: feedback.executor.as_deref() };
        // Measured joints come with a succeeded step, and must be the robot's, within limits:
        // a wrong report is refused whole, so the executor can send it again.
        if let Some(joints) = &feedback.joints {
            let wrong = if feedback.event != StepEvent::Succeeded {
                Err(ErrorMsg {
                    code: ErrorCode::InvalidValue,
                    message: format!("feedback for plan {:?}: joints come with a succeeded step only", feedback.plan_id),
                })
            } else {
                self.backend.validate_joints(joints).map_err(|e| ErrorMsg {
                    message: format!("feedback for plan {:?} step {}: {}", feedback.plan_id, feedback.step, e.message),
                    ..e
                })
            };
            if let Err(e) = wrong {
                return self.reject_about(&key, e, &about).await;
            }
        }
        // A grasp's hold is where the measured joints put the hand, when the executor sent
        // them; else the plan's last waypoint; else (a plan with heuristic checks has no
        // joints) the posture IK gives for the step's grasp. That IK is the three solves of
        // one sector (well under a millisecond), made under the world lock so that the hold
        // and the world it is applied to are one.
        let estimated = |step: &StepMsg, object: &ObjectMsg| match self.backend.hold_by_ik(object, step) {
            Ok(hold) => {
                info!(plan = %feedback.plan_id, step = feedback.step, "no joints for the grasp of {:?}: the hold is where IK puts the arm", object.id);
                Some(hold)
            }
            Err(e) => {
                warn!(plan = %feedback.plan_id, step = feedback.step, "the grasp of {:?} leaves no hold (the arm is taken at rest): {}", object.id, bounded(&e.message));
                None
            }
        };
        let hold_for = |step: &StepMsg, object: &ObjectMsg| match &feedback.joints {
            Some(joints) => match self.backend.hold_at_joints(object, step, joints) {
                Ok(hold) => Some(hold),
                Err(e) => {
                    warn!(plan = %feedback.plan_id, step = feedback.step, "the hold at the measured joints is not known, the plan's is taken: {}", bounded(&e.message));
                    hold_of(step, object.position).or_else(|| estimated(step, object))
                }
            },
            None => hold_of(step, object.position).or_else(|| estimated(step, object)),
        };
        let rules = self.config.replan.staleness();
        let result = {
            let mut st = self.lock();
            let kept = st.world.clone();
            let State { world, plans } = &mut *st;
            plans.apply_feedback_holding(world, &feedback, &hold_for).map(|mut outcome| {
                // A step's effect that leaves a world the planner refuses (a placement the
                // world model cannot tell is wrong) is not applied; the step still counts.
                if outcome.world_changed {
                    if let Err(e) = self.backend.validate_world(&world.snapshot()) {
                        world.roll_back_to(kept);
                        outcome.world_changed = false;
                        outcome.warning = Some(format!("step {} of plan {:?} is not applied to the world: {}", feedback.step, feedback.plan_id, e.message));
                    }
                }
                let invalidated = if outcome.world_changed { plans.invalidated(&world.snapshot(), &rules) } else { vec![] };
                (outcome, invalidated)
            })
        };
        let (outcome, invalidated) = match result {
            Ok(r) => r,
            Err(e) => return self.reject_about(&key, e, &about).await,
        };
        info!(plan = %feedback.plan_id, step = feedback.step, event = ?feedback.event, "executor feedback");
        // The step counts, but its effect was refused: the executor is told on `rejected`,
        // as for feedback refused as a whole.
        if let Some(w) = outcome.warning.clone() {
            let error = ErrorMsg { code: ErrorCode::InvalidValue, message: format!("the step counts, but its effect is not applied: {w}") };
            self.reject_about(&key, error, &about).await;
        }
        for message in &outcome.statuses {
            self.publish_status(message).await;
        }
        if let Some((old_id, _)) = outcome.replan {
            self.spawn_replace(old_id, "a step failed; replanned from the current world".into(), false);
        }
        for id in invalidated {
            self.spawn_replace(id, "an executed step changed the world near it".into(), true);
        }
    }

    async fn on_perception(self: &Arc<Self>, sample: Sample) {
        let key = sample.key_expr().as_str().to_owned();
        let outcome = match self.keys.parse(&key) {
            Ok(parsed) => self.ingest(&parsed, &sample),
            Err(e) => Err(ErrorMsg { code: ErrorCode::InvalidValue, message: e.to_string() }),
        };
        match outcome {
            Ok(invalidated) => {
                for id in invalidated {
                    self.spawn_replace(id, "the scene changed near it".into(), true);
                }
            }
            Err(e) => self.reject(&key, e).await,
        }
    }

    async fn answer<T: Serialize>(&self, query: &Query, key: &str, result: Result<T, ErrorMsg>) {
        self.answer_payload(query, key, result.map(|message| ZBytes::from(encode_json(&message)))).await;
    }

    /// [`Self::answer`] with the message already encoded.
    async fn answer_payload(&self, query: &Query, key: &str, result: Result<ZBytes, ErrorMsg>) {
        let sent = match result {
            Ok(payload) => query.reply(key, payload).encoding(Encoding::APPLICATION_JSON).await,
            Err(e) => {
                let e = bounded_error(e);
                warn!(key, code = ?e.code, "query refused: {}", e.message);
                query.reply_err(encode_json(&e)).encoding(Encoding::APPLICATION_JSON).await
            }
        };
        if let Err(e) = sent {
            error!("replying on {key} failed: {e}");
        }
    }

    /// Asks perception for the latest scene (a perception node answering gets refills a
    /// restarted daemon), waiting up to `timeout`; whether the world was filled. A scene is
    /// taken only while the world has had no change at all, so an answer that arrives after
    /// perception's own put (or after `--scene`) never undoes it.
    async fn ask_perception_for_its_scene(self: &Arc<Self>, timeout: Duration) -> bool {
        let replies = match self.session.get(self.keys.scene()).timeout(timeout).await {
            Ok(r) => r,
            Err(e) => {
                warn!("start-up scene query failed: {e}");
                return false;
            }
        };
        while let Ok(reply) = replies.recv_async().await {
            let Ok(sample) = reply.result() else { continue };
            match self.refill(sample) {
                Ok(Some(revision)) => {
                    info!(revision, "world filled from perception's latest scene");
                    return true;
                }
                Ok(None) => return false,
                Err(e) => warn!("perception's latest scene was refused: {}", bounded(&e.message)),
            }
        }
        debug!("no perception node answered the start-up scene query");
        false
    }

    /// The scene a sample carries, decoded and checked as every scene is.
    fn valid_scene(&self, sample: &Sample) -> Result<SceneMsg, ErrorMsg> {
        let scene: SceneMsg = decode_json(&sample.payload().to_bytes(), self.config.limits.max_payload_bytes, "scene")?;
        // The service's checks first: the object count bounds the planner's.
        super::validate::validate_scene(&scene, self.config.limits.max_objects)?;
        self.backend.validate_scene(&scene)?;
        Ok(scene)
    }

    /// The world replaced by the scene in `sample` if it is still untouched (revision 0):
    /// the new revision, or `None` when something changed the world first.
    fn refill(&self, sample: &Sample) -> Result<Option<u64>, ErrorMsg> {
        let scene = self.valid_scene(sample)?;
        let mut st = self.lock();
        if st.world.revision() != 0 {
            return Ok(None);
        }
        st.world.replace(scene).map(Some)
    }

    /// Asks perception again every [`REFILL_PERIOD`] while the world is untouched, until
    /// `limits.scene_refill_ms` after start. Peers that connect to the daemon, rather than
    /// the daemon to them, reach a restarted daemon only when their reconnection comes
    /// round, seconds after the start-up query found nobody.
    async fn keep_asking_for_the_scene(self: Arc<Self>, started: tokio::time::Instant) {
        let until = started + Duration::from_millis(self.config.limits.scene_refill_ms);
        loop {
            tokio::time::sleep(REFILL_PERIOD).await;
            if tokio::time::Instant::now() >= until || self.lock().world.revision() != 0 {
                return;
            }
            if self.ask_perception_for_its_scene(REFILL_PERIOD).await {
                return;
            }
        }
    }

    /// Fails when another daemon's liveliness token for this robot is visible: two planners
    /// for one robot would both plan every command and publish two plans for the executor.
    async fn refuse_a_second_daemon(&self) -> Result<(), ServiceError> {
        let replies = self
            .session
            .liveliness()
            .get(self.keys.alive())
            .timeout(Duration::from_millis(self.config.limits.scene_query_timeout_ms))
            .await
            .map_err(|e| ServiceError::zenoh("look for another daemon's liveliness token", e))?;
        while let Ok(reply) = replies.recv_async().await {
            if reply.result().is_ok() {
                return Err(ServiceError::AlreadyServed { robot: self.keys.robot().to_owned(), token: self.keys.alive() });
            }
        }
        Ok(())
    }

    async fn run_demo(self: Arc<Self>) {
        let command = self.config.demo.command.clone();
        info!("demo: sending {command:?}");
        let replies = match self.session.get(self.keys.command()).payload(command.clone()).timeout(DEMO_TIMEOUT).await {
            Ok(r) => r,
            Err(e) => return error!("demo query failed: {e}"),
        };
        match replies.recv_async().await {
            Ok(reply) => match reply.result() {
                Ok(sample) => match serde_json::from_slice::<PlanMsg>(&sample.payload().to_bytes()) {
                    Ok(plan) => println!("\n\"{command}\"\n{}", plan_table(&plan)),
                    Err(e) => error!("demo: the reply is not a plan: {e}"),
                },
                Err(err) => error!("demo: {}", String::from_utf8_lossy(&err.payload().to_bytes())),
            },
            Err(_) => error!("demo: no reply"),
        }
    }
}

fn payload_of(query: &Query) -> Vec<u8> {
    query.payload().map(|p| p.to_bytes().into_owned()).unwrap_or_default()
}

/// Runs the daemon until `shutdown` completes: opens the session, fills the world (perception's
/// latest scene, then `initial_scene` if given), declares every key, serves, then answers the
/// queries in flight, undeclares the token and closes the session.
pub async fn run(
    config: Config,
    backend: Arc<dyn PlanningBackend>,
    initial_scene: Option<SceneMsg>,
    shutdown: impl Future<Output = ()>,
) -> Result<(), ServiceError> {
    config.validate()?;
    let keys = Keys::new(&config.robot.name)?;
    let session = zenoh::open(zenoh_config(&config.zenoh)?).await.map_err(|e| ServiceError::zenoh("open the session", e))?;
    let kinds = Arc::new(config.commands.kinds()?);
    let shared = Arc::new(Shared {
        session: session.clone(),
        keys: keys.clone(),
        kinds,
        backend,
        planning: Semaphore::new(config.limits.planning_concurrency),
        admission: Admission::new(config.limits.max_pending_requests),
        state: Mutex::new(State {
            world: WorldModel::new(&config.robot.name, config.limits.max_objects),
            plans: PlanBook::new(&plan_id_prefix()),
        }),
        config,
        tasks: Mutex::new(JoinSet::new()),
    });
    let started = tokio::time::Instant::now();
    // Before any declaration: a second daemon must not answer a single query.
    shared.refuse_a_second_daemon().await?;
    let z = |what: &'static str| move |e: zenoh::Error| ServiceError::zenoh(what, e);
    // Perception and executor feedback share one queue, so they are handled in the order they
    // arrived: an executor reports a step, republishes the scene it changed, reports the next;
    // handled out of order, a stale scene would undo a step's effect or make a started plan
    // look waiting. (Zenoh's default queue size; a full queue holds the sender back.)
    let (world_tx, world_rx) = flume::bounded::<Sample>(256);
    let scene_sub = session
        .declare_subscriber(keys.scene())
        .with((world_tx.clone(), world_rx.clone()))
        .await
        .map_err(z("declare the scene subscriber"))?;
    let objects_sub = session
        .declare_subscriber(keys.objects_wildcard())
        .with((world_tx.clone(), world_rx.clone()))
        .await
        .map_err(z("declare the objects subscriber"))?;
    let feedback_sub = session
        .declare_subscriber(keys.feedback())
        .with((world_tx, world_rx.clone()))
        .await
        .map_err(z("declare the feedback subscriber"))?;
    let feedback_key = keys.feedback();
    let command_sub = session.declare_subscriber(keys.command()).await.map_err(z("declare the command subscriber"))?;
    let command_q = session.declare_queryable(keys.command()).await.map_err(z("declare the command queryable"))?;
    let world_q = session.declare_queryable(keys.world()).await.map_err(z("declare the world queryable"))?;
    let explain_q = session.declare_queryable(keys.explain()).await.map_err(z("declare the explain queryable"))?;
    let cancel_q = session.declare_queryable(keys.plan_cancel_wildcard()).await.map_err(z("declare the cancel queryable"))?;
    let cancel_sub = session.declare_subscriber(keys.plan_cancel_wildcard()).await.map_err(z("declare the cancel subscriber"))?;

    let scene_timeout = Duration::from_millis(shared.config.limits.scene_query_timeout_ms);
    shared.ask_perception_for_its_scene(scene_timeout).await;
    if let Some(scene) = initial_scene {
        shared.backend.validate_scene(&scene).map_err(|e| ServiceError::StartupScene(e.message.clone()))?;
        let revision = shared.lock().world.replace(scene).map_err(|e| ServiceError::StartupScene(e.message))?;
        info!(revision, "world filled from the start-up scene");
    }
    let token = session.liveliness().declare_token(keys.alive()).await.map_err(z("declare the liveliness token"))?;
    info!(robot = %keys.robot(), zid = %session.zid(), "clearwayd ready");
    // Not a tracked task: shutdown stops it rather than waiting for it.
    let refill = (shared.lock().world.revision() == 0).then(|| tokio::spawn(Arc::clone(&shared).keep_asking_for_the_scene(started)));
    if shared.config.demo.enabled {
        let me = Arc::clone(&shared);
        shared.spawn(Box::pin(me.run_demo()));
    }

    // Plans waited for too long fail (replan.ready_timeout_s, replan.executor_silence_s);
    // checked once a second.
    let ready_timeout = Duration::from_secs(shared.config.replan.ready_timeout_s);
    let silence_timeout = Duration::from_secs(shared.config.replan.executor_silence_s);
    let expires = !(ready_timeout.is_zero() && silence_timeout.is_zero());
    let mut expiry = tokio::time::interval(Duration::from_secs(1));
    expiry.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);

    tokio::pin!(shutdown);
    let served: Result<(), ServiceError> = loop {
        tokio::select! {
            () = &mut shutdown => break Ok(()),
            _ = expiry.tick(), if expires => shared.expire_plans(ready_timeout, silence_timeout).await,
            query = command_q.recv_async() => {
                let Ok(query) = query else { break Err(ServiceError::zenoh("receive", "the command queryable closed")) };
                let me = Arc::clone(&shared);
                shared.spawn(Box::pin(async move {
                    let asked = query.key_expr().as_str();
                    let result = if asked == me.keys.command() {
                        me.handle_command(payload_of(&query)).await
                    } else {
                        // A get on a wildcard ("clearway/*/command") reaches every robot's
                        // daemon, and each would plan and publish: a command names its robot.
                        Err(ErrorMsg {
                            code: ErrorCode::InvalidValue,
                            message: format!("a command names one robot: send it to {:?}, not to {asked:?}", me.keys.command()),
                        })
                    };
                    me.answer_payload(&query, &me.keys.command(), result).await;
                }));
            }
            query = explain_q.recv_async() => {
                let Ok(query) = query else { break Err(ServiceError::zenoh("receive", "the explain queryable closed")) };
                let me = Arc::clone(&shared);
                shared.spawn(Box::pin(async move {
                    let result = me.handle_explain(payload_of(&query)).await;
                    me.answer(&query, &me.keys.explain(), result).await;
                }));
            }
            query = cancel_q.recv_async() => {
                let Ok(query) = query else { break Err(ServiceError::zenoh("receive", "the cancel queryable closed")) };
                let key = query.key_expr().as_str().to_owned();
                // A get that only overlaps the cancel keys ("plans/**", someone browsing plans)
                // is no cancel: it gets no reply from here. One aimed at cancel keys does.
                if key.ends_with("/cancel") {
                    let result = shared.handle_cancel(&key, &payload_of(&query)).await;
                    shared.answer(&query, &key, result).await;
                }
            }
            sample = cancel_sub.recv_async() => {
                let Ok(sample) = sample else { break Err(ServiceError::zenoh("receive", "the cancel subscriber closed")) };
                let key = sample.key_expr().as_str().to_owned();
                let result = if sample.kind() == SampleKind::Delete {
                    Err(ErrorMsg { code: ErrorCode::MalformedPayload, message: "a delete on a plan's cancel key means nothing; put or get it".into() })
                } else {
                    shared.handle_cancel(&key, &sample.payload().to_bytes()).await.map(|_| ())
                };
                if let Err(e) = result {
                    let plan_id = match shared.keys.parse(&key) {
                        Ok(ParsedKey::PlanCancel(plan_id)) => Some(plan_id),
                        _ => None,
                    };
                    shared.reject_about(&key, e, &Refused { plan_id: plan_id.as_deref(), executor: None }).await;
                }
            }
            query = world_q.recv_async() => {
                let Ok(query) = query else { break Err(ServiceError::zenoh("receive", "the world queryable closed")) };
                let world: WorldMsg = shared.lock().world.snapshot();
                shared.answer(&query, &keys.world(), Ok(world)).await;
            }
            sample = command_sub.recv_async() => {
                let Ok(sample) = sample else { break Err(ServiceError::zenoh("receive", "the command subscriber closed")) };
                let me = Arc::clone(&shared);
                shared.spawn(Box::pin(async move {
                    let key = sample.key_expr().as_str().to_owned();
                    let result = if sample.kind() == SampleKind::Delete {
                        Err(ErrorMsg { code: ErrorCode::MalformedPayload, message: "a delete on command means nothing".into() })
                    } else if key != me.keys.command() {
                        // A put on a wildcard ("clearway/*/command") would reach every robot's
                        // daemon at once: a command names its robot, as perception keys do.
                        Err(ErrorMsg {
                            code: ErrorCode::InvalidValue,
                            message: format!("a command put names one robot: put it on {:?}, not on {key:?}", me.keys.command()),
                        })
                    } else {
                        me.handle_command(sample.payload().to_bytes().into_owned()).await.map(|_| ())
                    };
                    if let Err(e) = result {
                        me.reject(&key, e).await;
                    }
                }));
            }
            sample = world_rx.recv_async() => {
                let Ok(sample) = sample else { break Err(ServiceError::zenoh("receive", "the perception and feedback subscribers closed")) };
                if sample.key_expr().as_str() == feedback_key {
                    shared.handle_feedback(sample).await;
                } else {
                    shared.on_perception(sample).await;
                }
            }
        }
    };

    info!("shutting down: answering the queries in flight");
    if let Some(refill) = refill {
        refill.abort();
    }
    drop((command_q, explain_q, world_q, cancel_q, command_sub, scene_sub, objects_sub, feedback_sub, cancel_sub));
    shared.drain().await;
    shared.planning.close();
    token.undeclare().await.map_err(z("undeclare the liveliness token"))?;
    session.close().await.map_err(z("close the session"))?;
    info!("clearwayd stopped");
    served
}

#[cfg(test)]
mod tests {
    use super::id_difference;

    #[test]
    fn id_differences_name_at_most_ten_ids_then_count_the_rest() {
        assert_eq!(id_difference(&["a", "b", "c"], &["b"]), vec!["a", "c"]);
        assert!(id_difference(&["a"], &["a", "b"]).is_empty());
        let many: Vec<String> = (0..25).map(|i| format!("o{i:02}")).collect();
        let many: Vec<&str> = many.iter().map(String::as_str).collect();
        let named = id_difference(&many, &[]);
        assert_eq!(named.len(), 11);
        assert_eq!((named[0].as_str(), named[9].as_str(), named[10].as_str()), ("o00", "o09", "and 15 more"));
    }
}
