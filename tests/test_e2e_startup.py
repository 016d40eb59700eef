"""How a daemon starts on a network: one daemon per robot, refilled by perception that
connects to it, and configurations refused before they can break a command."""

from __future__ import annotations

import copy
import os
import subprocess
import time

from conftest import DaemonProcess, daemon_binary, endpoint, free_port, load_fixture, wait_until

from clearway import Commander, PerceptionPublisher, open_session


def test_a_second_daemon_for_the_same_robot_refuses_to_start() -> None:
    first = DaemonProcess("justin", listen=[endpoint(free_port())]).start()
    try:
        second = subprocess.run(
            [str(daemon_binary()), "--robot", "justin", "--listen", endpoint(free_port()), "--connect", first.listen[0]],
            capture_output=True, text=True, timeout=60,
        )
        assert second.returncode == 1, second.stderr
        assert "another clearwayd already serves robot \"justin\"" in second.stderr, second.stderr
        # Another robot on the same network is fine.
        other = DaemonProcess("justin_b", listen=[endpoint(free_port())], connect=first.listen).start()
        assert other.stop() == 0, other.log_tail()
    finally:
        assert first.stop() == 0, first.log_tail()


def test_a_restarted_daemon_is_refilled_by_perception_that_connects_to_it() -> None:
    """Perception connects to the daemon (the daemon listens): after a restart it reaches the
    new daemon only when its reconnection comes round, after the start-up query found
    nobody. The daemon keeps asking while its world is empty."""
    ep = endpoint(free_port())
    daemon = DaemonProcess("justin", listen=[ep]).start()
    session = open_session(connect=[ep])
    try:
        perception = PerceptionPublisher(session, "justin")
        commander = Commander(session, "justin", timeout=30)
        try:
            perception.publish_scene(load_fixture("paper-exp1")["scene"])
            wait_until(lambda: len(commander.world()["objects"]) == 4, 10, "the first daemon took the scene")
            assert daemon.stop() == 0
            daemon = DaemonProcess("justin", listen=[ep]).start()
            wait_until(lambda: sorted(o["id"] for o in commander.world()["objects"]) == ["0", "1", "2", "T"],
                       15, "the restarted daemon refilled from the perception queryable")
            assert "world filled from perception's latest scene" in daemon.log_path.read_text()
        finally:
            perception.close()
    finally:
        session.close()
        assert daemon.stop() == 0, daemon.log_tail()


def test_an_empty_world_stops_asking_once_perception_puts_a_scene() -> None:
    """A scene put while the daemon still asks is the world; no later answer replaces it."""
    ep = endpoint(free_port())
    daemon = DaemonProcess("justin", listen=[ep]).start()
    session = open_session(connect=[ep])
    try:
        perception = PerceptionPublisher(session, "justin")
        commander = Commander(session, "justin", timeout=30)
        try:
            scene = load_fixture("paper-exp1")["scene"]
            perception.publish_scene(scene)
            wait_until(lambda: commander.world()["revision"] >= 1, 10, "the put reached the daemon")
            revision = commander.world()["revision"]
            time.sleep(1.5)  # three periods of asking, had the daemon kept on
            assert commander.world()["revision"] == revision
        finally:
            perception.close()
    finally:
        session.close()
        assert daemon.stop() == 0, daemon.log_tail()


def test_configurations_that_would_break_every_command_are_refused_at_start(tmp_path) -> None:
    cases = {
        "{limits: {planning_concurrency: 100000}}": "limits.planning_concurrency",
        "{ik: {position_tolerance: -1}}": "ik.position_tolerance",
        "{ik: {orientation_weight: NaN}}": "ik.orientation_weight",
        "{planner: {sector_width: 1e-9}}": "planner.sector_width",
        "{planner: {approach_samples: 100000000000}}": "planner.approach_samples",
        "{zenoh: {config_file: 'z.json5', listen: ['tcp/127.0.0.1:1']}}": "zenoh.listen",
        "{replan: {ready_timeout_s: 1.9}}": "replan.ready_timeout_s: invalid type: floating point",
        "{replan: {executor_silence_s: -300}}": "replan.executor_silence_s: invalid value: integer `-300`",
        "[{name: 'rollin'}]": "it must be an object",
        "{commands: {kinds: {toy: ['rubber duck']}}}": "commands.kinds: the head noun \"rubber duck\" is not one word",
    }
    for text, key in cases.items():
        path = tmp_path / "c.json5"
        path.write_text(text)
        out = subprocess.run([str(daemon_binary()), "--config", str(path)], capture_output=True, text=True, timeout=60)
        assert out.returncode == 1 and key in out.stderr, (text, out.stderr)
    zenoh_file = tmp_path / "z.json5"
    zenoh_file.write_text("{mode: 'peer'}")
    out = subprocess.run([str(daemon_binary()), "--zenoh-config", str(zenoh_file), "--listen", "tcp/127.0.0.1:1"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and "used untouched" in out.stderr, out.stderr


def test_endpoints_zenoh_cannot_open_are_refused_in_plain_words() -> None:
    port = free_port()
    cases = {
        f"udp/127.0.0.1:{port}": "Unicast not supported for udp protocol (clearwayd is built with the tcp and tls transports only)",
        f"tls/127.0.0.1:{port}": f"Cannot create a new TLS listener on 127.0.0.1:{port}. Missing TLS private key.",
    }
    for listen, message in cases.items():
        out = subprocess.run([str(daemon_binary()), "--listen", listen], capture_output=True, text=True, timeout=60,
                             env={k: v for k, v in os.environ.items() if k != "RUST_BACKTRACE"})
        assert out.returncode == 1, out.stderr
        assert f"Error: zenoh open the session failed: {message}\n" in out.stderr, out.stderr
        assert ".rs:" not in out.stderr.split("Error:", 1)[1], "Rust source locations are noise to a user"


def test_a_site_s_kinds_of_object_are_read_in_commands(tmp_path) -> None:
    """A config's commands.kinds adds a kind ("toy") and a word to a built-in one ("drink"):
    over Zenoh, "grasp the toy" and "bring me a drink" name the objects of those words."""
    config = tmp_path / "kinds.json5"
    config.write_text("{commands: {kinds: {toy: ['duck'], drink: ['flute']}}}")
    port = free_port()
    daemon = DaemonProcess(listen=[endpoint(port)], extra_args=["--config", str(config)]).start()
    session = open_session(connect=[endpoint(port)])
    try:
        commander = Commander(session, "justin", timeout=60.0)
        perception = PerceptionPublisher(session, "justin")
        scene = copy.deepcopy(load_fixture("free")["scene"])
        base = scene["objects"][0]
        for oid, label, y in (("duck_1", "rubber duck", 0.25), ("flute_1", "flute", -0.25)):
            scene["objects"].append({**copy.deepcopy(base), "id": oid, "label": label, "position": [base["position"][0], y, base["position"][2]]})
        before = commander.world()["revision"]
        perception.publish_scene(scene)
        wait_until(lambda: commander.world()["revision"] > before)
        assert commander.command("grasp the toy", checks="heuristic")["target"] == "duck_1"
        drink = commander.command("bring me a drink", checks="heuristic")
        assert "flute_1" in {drink["target"], *drink["alternatives"]}
        perception.close()
    finally:
        session.close()
        assert daemon.stop() == 0
