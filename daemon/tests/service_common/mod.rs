//! Shared pieces of the service integration tests: a scripted planning backend, a daemon run
//! in-process on a free loopback port, and a client session connected to it.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use clearway::service::{self, Config, PlanRequest, PlanningBackend, StopFlag};
use clearway_proto::*;
use serde::de::DeserializeOwned;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::Subscriber;
use zenoh::sample::Sample;
use zenoh::Session;

/// Objects within this distance of the target (centre to centre) block it.
pub const BLOCK_RADIUS: f64 = 0.245;

/// A planner stand-in with known answers: every other object within `BLOCK_RADIUS` of the
/// target is removed (nearest first) to `[0.40, -0.60 + 0.12 k]`, then the target is grasped;
/// an unmovable blocker makes the plan infeasible.
pub struct ScriptedBackend {
    /// Each plan call sleeps this long (to have queries in flight).
    pub delay: Duration,
    /// How many plans were computed.
    pub plans: AtomicUsize,
    /// The thread count each plan was given, in the order they started.
    pub threads: std::sync::Mutex<Vec<usize>>,
}

impl ScriptedBackend {
    pub fn new(delay: Duration) -> Arc<Self> {
        Arc::new(Self { delay, plans: AtomicUsize::new(0), threads: std::sync::Mutex::new(Vec::new()) })
    }
}

fn distance(a: &ObjectMsg, b: &ObjectMsg) -> f64 {
    (a.position[0] - b.position[0]).hypot(a.position[1] - b.position[1])
}

fn waypoint(name: WaypointName, x: f64, y: f64) -> WaypointMsg {
    WaypointMsg {
        name,
        tcp: PoseMsg { position: [x, y, 0.1], quaternion: [0.0, 0.0, 0.0, 1.0] },
        joints: BTreeMap::from([("torso_joint1".to_owned(), 0.0)]),
    }
}

impl PlanningBackend for ScriptedBackend {
    fn validate_scene(&self, scene: &SceneMsg) -> Result<(), ErrorMsg> {
        let table = scene.table.clone().unwrap_or_else(service::world_model::default_table);
        scene.objects.iter().try_for_each(|o| self.validate_object(o, &table, &mut std::iter::empty()))
    }

    fn validate_world(&self, _world: &WorldMsg) -> Result<(), ErrorMsg> {
        Ok(())
    }

    fn validate_object(&self, object: &ObjectMsg, _table: &TableMsg, _others: &mut dyn Iterator<Item = &ObjectMsg>) -> Result<(), ErrorMsg> {
        let height = match object.shape {
            ShapeMsg::Cylinder { height, .. } => height,
            ShapeMsg::Box { size, .. } => size[2],
        };
        if height > 1.0 {
            return Err(ErrorMsg { code: ErrorCode::InvalidValue, message: format!("object {:?} is taller than 1 m", object.id) });
        }
        Ok(())
    }

    fn plan(&self, world: &WorldMsg, request: &PlanRequest, threads: usize, stop: &StopFlag) -> Result<PlanMsg, ErrorMsg> {
        self.threads.lock().unwrap().push(threads);
        // The delay stands for a search: it ends early when the plan is cancelled, as the
        // planner's does.
        let until = std::time::Instant::now() + self.delay;
        while std::time::Instant::now() < until {
            if stop.is_set() {
                return Err(ErrorMsg { code: ErrorCode::Cancelled, message: "the search was stopped before it finished".into() });
            }
            std::thread::sleep(Duration::from_millis(5).min(until.saturating_duration_since(std::time::Instant::now())));
        }
        self.plans.fetch_add(1, Ordering::SeqCst);
        let target = world.objects.iter().find(|o| o.id == request.target).ok_or_else(|| ErrorMsg {
            code: ErrorCode::UnknownObject,
            message: format!("no {}", request.target),
        })?;
        let arm = request.arms[0];
        let mut blockers: Vec<&ObjectMsg> =
            world.objects.iter().filter(|o| o.id != target.id && distance(o, target) < BLOCK_RADIUS).collect();
        blockers.sort_by(|a, b| distance(a, target).total_cmp(&distance(b, target)).then(a.id.cmp(&b.id)));
        let mut plan = PlanMsg {
            plan_id: String::new(),
            world_revision: world.revision,
            status: PlanOutcome::Ok,
            reason: None,
            target: target.id.clone(),
            alternatives: vec![],
            arms: request.arms.clone(),
            checks: request.checks,
            steps: vec![],
            diagnostics: DiagnosticsMsg::default(),
        };
        let fixed: Vec<String> = blockers.iter().filter(|o| !o.movable).map(|o| o.id.clone()).collect();
        if !fixed.is_empty() {
            plan.status = PlanOutcome::Infeasible;
            plan.reason = Some(InfeasibleMsg {
                code: InfeasibleCode::UnmovableBlocker,
                message: format!("blocked by unmovable {fixed:?}"),
                blockers: fixed,
            });
            return Ok(plan);
        }
        for (k, o) in blockers.iter().enumerate() {
            plan.steps.push(StepMsg {
                action: StepAction::Remove,
                object: o.id.clone(),
                arm,
                sector: 9,
                phi: 0.829,
                p: 0.0011,
                place: Some([0.40, -0.60 + 0.12 * k as f64]),
                waypoints: vec![waypoint(WaypointName::Pregrasp, o.position[0], o.position[1])],
            });
        }
        plan.steps.push(StepMsg {
            action: StepAction::Grasp,
            object: target.id.clone(),
            arm,
            sector: 10,
            phi: 0.916,
            p: 0.0059,
            place: None,
            waypoints: vec![waypoint(WaypointName::Pregrasp, target.position[0], target.position[1])],
        });
        Ok(plan)
    }

    fn rank_candidates(&self, world: &WorldMsg, candidates: &[String], _arms: &[ArmName]) -> Vec<f64> {
        candidates
            .iter()
            .map(|id| world.objects.iter().find(|o| &o.id == id).map_or(f64::INFINITY, |o| o.position[0].hypot(o.position[1])))
            .collect()
    }

    fn explain(&self, world: &WorldMsg, request: &ExplainRequest) -> Result<ExplainReply, ErrorMsg> {
        Ok(ExplainReply {
            object: request.object.clone(),
            world_revision: world.revision,
            histograms: vec![],
            reachability: vec![],
            tree: RemovalTreeMsg {
                nodes: vec![TreeNodeMsg { id: 0, parent: None, depth: 0, removed: vec![], removal: None, leaf: true, target_p: Some(0.0) }],
                edges: vec![],
                leaves: vec![0],
                chosen_leaf: Some(0),
                budget_spent: false,
            },
            infeasible: None,
        })
    }

    /// Joints named `bad_*` are no joints of the scripted robot.
    fn validate_joints(&self, joints: &BTreeMap<String, f64>) -> Result<(), ErrorMsg> {
        match joints.keys().find(|name| name.starts_with("bad_")) {
            Some(name) => Err(ErrorMsg { code: ErrorCode::InvalidValue, message: format!("joint {name:?} is no joint of the robot") }),
            None => Ok(()),
        }
    }

    /// The hold at measured joints: those joints, the object 10 cm up.
    fn hold_at_joints(&self, object: &ObjectMsg, _step: &StepMsg, joints: &BTreeMap<String, f64>) -> Result<HoldMsg, ErrorMsg> {
        let [x, y, z] = object.position;
        Ok(HoldMsg { joints: joints.clone(), position: [x, y, z + 0.1] })
    }

    /// The scripted robot has no kinematics: no hold without joints.
    fn hold_by_ik(&self, object: &ObjectMsg, _step: &StepMsg) -> Result<HoldMsg, ErrorMsg> {
        Err(ErrorMsg { code: ErrorCode::InvalidValue, message: format!("the scripted robot solves no IK for {:?}", object.id) })
    }
}

/// A port nobody listens on right now.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// The paper-exp1 fixture's scene, from the repository copy.
pub fn fixture_scene(name: &str) -> SceneMsg {
    let path = format!("{}/../tests/fixtures/scenes/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let value: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    serde_json::from_value(value["scene"].clone()).unwrap()
}

/// A config listening on loopback `port` only, multicast off.
pub fn test_config(port: u16) -> Config {
    let mut config = Config::default();
    config.zenoh.listen = vec![format!("tcp/127.0.0.1:{port}")];
    config.limits.scene_query_timeout_ms = 300;
    config
}

/// A daemon running in-process.
pub struct Daemon {
    pub port: u16,
    stop: Option<oneshot::Sender<()>>,
    pub handle: JoinHandle<Result<(), service::ServiceError>>,
}

impl Daemon {
    pub fn start(config: Config, backend: Arc<dyn PlanningBackend>, scene: Option<SceneMsg>) -> Self {
        let port = config.zenoh.listen[0].rsplit(':').next().unwrap().parse().unwrap();
        let (stop, stopped) = oneshot::channel::<()>();
        let handle = tokio::spawn(service::run(config, backend, scene, async move {
            let _ = stopped.await;
        }));
        Self { port, stop: Some(stop), handle }
    }

    /// Asks the daemon to stop (as a signal would) and waits for `run` to return.
    pub async fn stop(mut self) -> Result<(), service::ServiceError> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        tokio::time::timeout(Duration::from_secs(20), self.handle).await.expect("daemon stops").expect("daemon task")
    }
}

/// A client session connected to the daemon on `port`.
pub async fn client(port: u16) -> Session {
    let mut config = zenoh::Config::default();
    config.insert_json5("mode", "\"peer\"").unwrap();
    config.insert_json5("listen/endpoints", "[\"tcp/127.0.0.1:0\"]").unwrap();
    config.insert_json5("connect/endpoints", &format!("[\"tcp/127.0.0.1:{port}\"]")).unwrap();
    config.insert_json5("scouting/multicast/enabled", "false").unwrap();
    zenoh::open(config).await.unwrap()
}

/// Waits for the daemon's liveliness token (then its queryables answer).
pub async fn wait_alive(session: &Session, keys: &Keys) {
    for _ in 0..100 {
        let replies = session.liveliness().get(keys.alive()).timeout(Duration::from_millis(300)).await.unwrap();
        if let Ok(reply) = replies.recv_async().await {
            if reply.result().is_ok() {
                tokio::time::sleep(Duration::from_millis(100)).await;
                return;
            }
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("the daemon never declared its liveliness token");
}

/// The robot's keys.
pub fn keys() -> Keys {
    Keys::new("justin").unwrap()
}

/// A get with `payload`: the decoded reply, or the decoded error body.
pub async fn get<T: DeserializeOwned>(session: &Session, key: &str, payload: impl Into<Vec<u8>>) -> Result<T, ErrorMsg> {
    let replies = session.get(key).payload(payload.into()).timeout(Duration::from_secs(20)).await.unwrap();
    let reply = replies.recv_async().await.expect("one reply");
    match reply.result() {
        Ok(sample) => {
            assert_eq!(sample.encoding(), &zenoh::bytes::Encoding::APPLICATION_JSON);
            Ok(serde_json::from_slice(&sample.payload().to_bytes()).expect("reply decodes"))
        }
        Err(err) => Err(serde_json::from_slice(&err.payload().to_bytes()).expect("error body decodes")),
    }
}

/// The world as the daemon answers it.
pub async fn world(session: &Session) -> WorldMsg {
    get(session, &keys().world(), Vec::new()).await.expect("world reply")
}

/// Puts a JSON message.
pub async fn put_json<T: serde::Serialize>(session: &Session, key: &str, message: &T) {
    session.put(key, serde_json::to_vec(message).unwrap()).await.unwrap();
}

/// Polls the world until `done` holds.
pub async fn world_until(session: &Session, done: impl Fn(&WorldMsg) -> bool) -> WorldMsg {
    for _ in 0..100 {
        let w = world(session).await;
        if done(&w) {
            return w;
        }
        tokio::time::sleep(Duration::from_millis(30)).await;
    }
    panic!("the world never reached the expected state: {:?}", world(session).await);
}

/// The next sample's decoded payload, within 10 s.
pub async fn next<T: DeserializeOwned>(sub: &Subscriber<FifoChannelHandler<Sample>>) -> T {
    let sample = tokio::time::timeout(Duration::from_secs(10), sub.recv_async()).await.expect("a sample in time").unwrap();
    serde_json::from_slice(&sample.payload().to_bytes()).expect("sample decodes")
}

/// Whether a sample arrives within `wait`.
pub async fn nothing_within(sub: &Subscriber<FifoChannelHandler<Sample>>, wait: Duration) -> bool {
    tokio::time::timeout(wait, sub.recv_async()).await.is_err()
}

/// A started daemon with the paper-exp1 scene loaded, and a connected client.
pub async fn started(backend: Arc<dyn PlanningBackend>, config: impl FnOnce(&mut Config)) -> (Daemon, Session) {
    let mut cfg = test_config(free_port());
    config(&mut cfg);
    let daemon = Daemon::start(cfg, backend, Some(fixture_scene("paper-exp1")));
    let session = client(daemon.port).await;
    wait_alive(&session, &keys()).await;
    (daemon, session)
}
