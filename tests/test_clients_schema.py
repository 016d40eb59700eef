"""What the clients send conforms to the committed JSON Schemas of the wire contract."""

from __future__ import annotations

import json
import threading
import time
from typing import Any, Callable

import pytest
from conftest import FIXTURE_NAMES, endpoint, free_port, load_fixture, wait_until

from clearway import Commander, ExecutorSim, FailureInjection, open_session
from clearway.keys import Keys


@pytest.mark.parametrize("name", FIXTURE_NAMES)
def test_fixture_scenes_are_scene_messages(name: str, validate: Callable[[str, Any], None]) -> None:
    scene = load_fixture(name)["scene"]
    validate("scene", scene)
    for obj in scene["objects"]:
        validate("object", obj)


def test_commander_bodies_are_command_and_explain_requests(fake_daemon: Any, validate: Callable[[str, Any], None]) -> None:
    fake = fake_daemon(lambda key, payload: {"ok": True})
    session = open_session(connect=[fake.endpoint])
    try:
        commander = Commander(session, timeout=10)
        commander.wait_alive(timeout=10)
        commander.command("grasp the green bottle", arms=["right", "left"], checks="full")
        commander.command({"task": "grasp", "target": {"label": "bottle", "attributes": {"color": "green"}}})
        commander.explain("T", arms=["left"], checks="heuristic")
    finally:
        session.close()
    bodies = [json.loads(p) for _, p in fake.received]
    validate("command", bodies[0])
    validate("command", bodies[1])
    validate("explain_request", bodies[2])


def test_executor_feedback_and_scenes_conform(validate: Callable[[str, Any], None]) -> None:
    ep = endpoint(free_port())
    server, client = open_session(listen=[ep]), open_session(connect=[ep])
    keys = Keys("justin")
    got: dict[str, list[Any]] = {"feedback": [], "scene": []}
    lock = threading.Lock()

    def collect(kind: str) -> Callable[[Any], None]:
        def on(sample: Any) -> None:
            with lock:
                got[kind].append(json.loads(sample.payload.to_bytes()))
        return on

    subs = [server.declare_subscriber(keys.feedback, collect("feedback")),
            server.declare_subscriber(keys.scene, collect("scene"))]
    try:
        time.sleep(0.3)
        fixture = load_fixture("paper-exp1")
        with ExecutorSim(client, scene=fixture, failures=[FailureInjection(0, 1, "slipped")]) as executor:
            time.sleep(0.3)
            steps = [{"action": "remove", "object": "1", "arm": "right", "sector": 9, "phi": 0.83, "p": 0.001,
                      "place": [0.4, -0.6], "waypoints": []},
                     {"action": "grasp", "object": "T", "arm": "right", "sector": 10, "phi": 0.92, "p": 0.006,
                      "waypoints": []}]
            server.put(keys.plan("a"), json.dumps({"plan_id": "a", "status": "ok", "steps": steps}))
            executor.wait_for(1, timeout=10)
        wait_until(lambda: len(got["feedback"]) == 4 and len(got["scene"]) == 1, 5, "feedback and scene")
        for message in got["feedback"]:
            validate("feedback", message)
        validate("scene", got["scene"][0])
    finally:
        for s in subs:
            s.undeclare()
        client.close()
        server.close()
