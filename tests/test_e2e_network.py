"""Several daemons on one Zenoh network, restarts, and shutdown during a command."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from typing import Any

import pytest
from conftest import DaemonProcess, endpoint, free_port, load_fixture, publish_and_wait, wait_until

from clearway import Commander, PerceptionPublisher, open_session

ROUTER_SCRIPT = """
import signal, sys, threading, zenoh
from clearway.session import open_session
session = open_session(listen=[sys.argv[1]], mode="router")
stop = threading.Event()
signal.signal(signal.SIGTERM, lambda *_: stop.set())
print("ready", flush=True)
stop.wait()
session.close()
"""


@pytest.fixture
def router() -> Iterator[str]:
    """A Zenoh router in its own process on a free loopback port; yields its endpoint."""
    ep = endpoint(free_port())
    proc = subprocess.Popen([sys.executable, "-c", ROUTER_SCRIPT, ep], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
    yield ep
    proc.terminate()
    assert proc.wait(timeout=20) == 0


def _client_daemon(robot: str, router: str) -> DaemonProcess:
    return DaemonProcess(robot, connect=[router], mode="client").start(wait_endpoint=router)


def test_two_robots_on_one_network_get_their_own_commands(router: str) -> None:
    daemons = [_client_daemon("justin", router), _client_daemon("justin_b", router)]
    session = open_session(connect=[router], mode="client")
    try:
        a, b = Commander(session, "justin", timeout=60), Commander(session, "justin_b", timeout=60)
        pub_a, pub_b = PerceptionPublisher(session, "justin"), PerceptionPublisher(session, "justin_b")
        try:
            publish_and_wait(pub_a, a, load_fixture("free"))
            publish_and_wait(pub_b, b, load_fixture("paper-exp1"))
            plan_a = a.command("grasp the green bottle", checks="heuristic")
            plan_b = b.command("grasp the green bottle with the right hand", checks="heuristic")
            assert plan_a["target"] == "bottle_1" and plan_a["steps"][-1]["object"] == "bottle_1"
            assert plan_b["target"] == "T" and plan_b["steps"][-1]["object"] == "T"
            assert plan_b["arms"] == ["right"]
            assert a.world()["robot"] == "justin" and b.world()["robot"] == "justin_b"
            assert sorted(o["id"] for o in b.world()["objects"]) == ["0", "1", "2", "T"]
        finally:
            pub_a.close()
            pub_b.close()
    finally:
        session.close()
        codes = [d.stop() for d in daemons]
    assert codes == [0, 0], [d.log_tail() for d in daemons]


def test_restarted_daemon_is_refilled_and_serves_the_same_clients(router: str) -> None:
    daemon = _client_daemon("justin", router)
    session = open_session(connect=[router], mode="client")
    try:
        commander = Commander(session, "justin", timeout=60)
        perception = PerceptionPublisher(session, "justin")
        try:
            publish_and_wait(perception, commander, load_fixture("paper-exp1"))
            before = commander.command("grasp the green bottle with the right hand", checks="heuristic")
            assert daemon.stop() == 0
            daemon = _client_daemon("justin", router)
            # The new daemon asked for the latest scene at start-up: no new publish needed.
            wait_until(lambda: sorted(o["id"] for o in commander.world()["objects"]) == ["0", "1", "2", "T"],
                       10, "the restarted daemon refilled from the perception queryable")
            after = commander.command("grasp the green bottle with the right hand", checks="heuristic")
            assert after["plan_id"] != before["plan_id"]
            assert [s["object"] for s in after["steps"]] == [s["object"] for s in before["steps"]]
        finally:
            perception.close()
    finally:
        session.close()
        assert daemon.stop() == 0, daemon.log_tail()


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_stop_signal_during_a_command_still_replies_and_exits_zero(signum: signal.Signals) -> None:
    daemon = DaemonProcess("justin", listen=[endpoint(free_port())]).start()
    session = open_session(connect=daemon.listen)
    try:
        commander = Commander(session, "justin", timeout=120)
        perception = PerceptionPublisher(session, "justin")
        try:
            publish_and_wait(perception, commander, load_fixture("clutter-20"))
            result: dict[str, Any] = {}

            def send() -> None:
                try:
                    result["plan"] = commander.command("grasp the green bottle")
                except Exception as err:  # the assertion below reports it
                    result["error"] = err

            # The signal goes once the daemon says it is planning the command, so that the
            # command is surely in flight (a full plan of clutter-20 takes tens of ms here).
            planning = threading.Event()
            statuses = session.declare_subscriber(
                commander.keys.plan_status_wildcard,
                lambda sample: planning.set() if b'"planning"' in sample.payload.to_bytes() else None)
            sender = threading.Thread(target=send)
            sender.start()
            assert planning.wait(timeout=60), "no planning status"
            assert daemon.running()
            daemon.proc.send_signal(signum)
            sender.join(timeout=120)
            statuses.undeclare()
            assert "error" not in result, result.get("error")
            assert result["plan"]["target"] == "bottle_1"
            assert result["plan"]["status"] in ("ok", "infeasible")
        finally:
            perception.close()
    finally:
        session.close()
        code = daemon.stop(timeout=120)
    assert code == 0, daemon.log_tail()
    log = daemon.log_path.read_text(encoding="utf-8")
    shutdown, published = log.find("shutting down: answering the queries in flight"), log.find("plan published")
    assert -1 < shutdown < published, "the command was answered before the shutdown began:\n" + daemon.log_tail()
