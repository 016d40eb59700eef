//! Start-up and shutdown: the daemon asks perception for the latest scene, answers in-flight
//! queries when stopped, and the real binary exits 0 on SIGTERM.

mod service_common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use clearway_proto::*;
use service_common::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_answers_the_query_in_flight() {
    let (daemon, session) = started(ScriptedBackend::new(Duration::from_millis(1500)), |_| {}).await;
    let k = keys();
    let statuses = session.declare_subscriber(k.plan_status_wildcard()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let asker = session.clone();
    let command = k.command();
    let in_flight = tokio::spawn(async move { get::<PlanMsg>(&asker, &command, "grasp the green bottle").await });
    let planning: PlanStatusMsg = next(&statuses).await;
    assert_eq!(planning.state, PlanState::Planning);
    let watcher = client(daemon.port).await;
    let alive = watcher.liveliness().declare_subscriber(k.alive()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;

    daemon.stop().await.expect("run returns Ok");
    let plan = in_flight.await.unwrap().expect("the query in flight got its plan");
    assert_eq!(plan.target, "T");
    let token_gone = tokio::time::timeout(Duration::from_secs(5), alive.recv_async()).await.unwrap().unwrap();
    assert_eq!(token_gone.kind(), zenoh::sample::SampleKind::Delete, "the liveliness token is undeclared");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_perception_node_answering_gets_refills_a_started_daemon() {
    let port = free_port();
    let k = keys();
    // Perception listens first; the daemon connects to it.
    let mut config = zenoh::Config::default();
    config.insert_json5("listen/endpoints", &format!("[\"tcp/127.0.0.1:{port}\"]")).unwrap();
    config.insert_json5("scouting/multicast/enabled", "false").unwrap();
    let perception = zenoh::open(config).await.unwrap();
    let scene = fixture_scene("clutter-20");
    let queryable = perception.declare_queryable(k.scene()).await.unwrap();
    let answer = scene.clone();
    let scene_key = k.scene();
    tokio::spawn(async move {
        while let Ok(query) = queryable.recv_async().await {
            query.reply(&scene_key, serde_json::to_vec(&answer).unwrap()).await.unwrap();
        }
    });
    let mut cfg = test_config(free_port());
    cfg.zenoh.connect = vec![format!("tcp/127.0.0.1:{port}")];
    cfg.limits.scene_query_timeout_ms = 3000;
    let daemon = Daemon::start(cfg, ScriptedBackend::new(Duration::ZERO), None);
    wait_alive(&perception, &k).await;
    let w = world(&perception).await;
    assert_eq!(w.revision, 1);
    let mut ids: Vec<String> = scene.objects.iter().map(|o| o.id.clone()).collect();
    ids.sort();
    assert_eq!(w.objects.iter().map(|o| o.id.clone()).collect::<Vec<_>>(), ids);
    daemon.stop().await.unwrap();
}

#[test]
fn the_binary_serves_and_exits_cleanly_on_sigterm() {
    let port = free_port();
    let scene = format!("{}/../tests/fixtures/scenes/paper-exp1.json", env!("CARGO_MANIFEST_DIR"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_clearwayd"))
        .args(["--listen", &format!("tcp/127.0.0.1:{port}"), "--scene", &scene, "--robot", "justin"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let plan = runtime.block_on(async {
        let session = client(port).await;
        wait_alive(&session, &keys()).await;
        get::<PlanMsg>(&session, &keys().command(), "grasp the green bottle with the right hand").await
    });
    let plan = plan.expect("the binary answers with a plan");
    assert_eq!(plan.target, "T");
    assert_eq!(plan.world_revision, 1);
    let killed = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(killed.success());
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "clearwayd did not stop on SIGTERM");
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut log = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut log).unwrap();
    assert_eq!(status.code(), Some(0), "{log}");
    assert!(log.contains("clearwayd stopped"), "{log}");
}

#[test]
fn an_unknown_config_key_stops_the_binary_with_its_name() {
    let dir = std::env::temp_dir().join(format!("clearway-config-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.json5");
    std::fs::write(&file, "{limits: {max_objetcs: 3}}").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_clearwayd")).arg("--config").arg(&file).output().unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("max_objetcs"), "{stderr}");
}

#[test]
fn the_demo_plans_over_zenoh_prints_the_table_and_keeps_serving() {
    let port = free_port();
    let mut child = Command::new(env!("CARGO_BIN_EXE_clearwayd"))
        .args(["--demo", "--listen", &format!("tcp/127.0.0.1:{port}")])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let (lines_tx, lines_rx) = std::sync::mpsc::channel::<String>();
    std::thread::spawn(move || {
        for line in std::io::BufRead::lines(std::io::BufReader::new(stdout)).map_while(Result::ok) {
            let _ = lines_tx.send(line);
        }
    });
    let mut printed = Vec::new();
    while !printed.iter().any(|l: &String| l.trim_start().starts_with("0  ")) {
        printed.push(lines_rx.recv_timeout(Duration::from_secs(30)).expect("the demo prints its plan"));
    }
    let text = printed.join("\n");
    assert!(text.contains("\"grasp the green bottle with the right hand\""), "{text}");
    assert!(text.contains("for target T") && text.contains("arms right"), "{text}");
    assert!(text.contains("phi/deg"), "{text}");
    // Still serving after the demo.
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let w = runtime.block_on(async {
        let session = client(port).await;
        wait_alive(&session, &keys()).await;
        world(&session).await
    });
    assert_eq!(w.objects.len(), 4, "the embedded paper-exp1 scene");
    Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "clearwayd did not stop on SIGINT");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(status.code(), Some(0));
}
