"""Commander, PerceptionPublisher and ExecutorSim over real Zenoh sessions, against an
in-process stand-in of the daemon (no binary needed)."""

from __future__ import annotations

import json
import threading
import time
from typing import Any

import pytest
import zenoh
from conftest import FakeDaemon, load_fixture, wait_until

from clearway import Commander, DaemonError, ExecutorSim, FailureInjection, NoReplyError, PerceptionPublisher, open_session
from clearway.executor import SimWorld
from clearway.keys import Keys

PLAN = {"plan_id": "p1", "world_revision": 3, "status": "ok", "target": "T", "arms": ["right"],
        "checks": "heuristic", "steps": [], "diagnostics": {"tree": {"nodes": [], "edges": [], "leaves": []},
                                                            "histograms": []}}


def test_commander_returns_the_plan_and_sends_json(fake_daemon: Any) -> None:
    fake: FakeDaemon = fake_daemon(lambda key, payload: PLAN if key.endswith("/command") else {"revision": 9})
    session = open_session(connect=[fake.endpoint])
    try:
        commander = Commander(session, timeout=10)
        commander.wait_alive(timeout=10)
        plan = commander.command("grasp the green bottle", arms=["right"], checks="heuristic")
        assert plan == PLAN
        key, payload = fake.received[-1]
        assert key == "clearway/justin/command"
        assert json.loads(payload) == {"text": "grasp the green bottle", "arms": ["right"], "checks": "heuristic"}
        commander.command({"task": "grasp", "target": {"id": "T"}})
        assert json.loads(fake.received[-1][1]) == {"task": "grasp", "target": {"id": "T"}}
        assert commander.world()["revision"] == 9
        assert fake.received[-1] == ("clearway/justin/world", None)
        commander.explain("T", arms=["left"])
        assert json.loads(fake.received[-1][1]) == {"object": "T", "arms": ["left"]}
    finally:
        session.close()


def test_commander_raises_the_daemons_error(fake_daemon: Any) -> None:
    fake = fake_daemon(lambda key, payload: ("err", {"code": "unknown_target", "message": "no purple cup"}))
    session = open_session(connect=[fake.endpoint])
    try:
        commander = Commander(session, timeout=10)
        commander.wait_alive(timeout=10)
        with pytest.raises(DaemonError) as info:
            commander.command("grasp the purple cup")
        assert info.value.code == "unknown_target"
        assert info.value.message == "no purple cup"
        assert info.value.key == "clearway/justin/command"
        assert "unknown_target: no purple cup" in str(info.value)
    finally:
        session.close()


def test_error_body_that_is_not_code_message_becomes_internal() -> None:
    assert DaemonError.from_body(b"boom").code == "internal"
    assert DaemonError.from_body(b'{"x": 1}').code == "internal"
    assert DaemonError.from_body(b'{"code": "unavailable", "message": "busy"}').message == "busy"


def test_commander_without_daemon_says_so() -> None:
    session = open_session()
    try:
        commander = Commander(session, robot="nobody", timeout=0.3)
        assert not commander.is_alive(timeout=0.2)
        with pytest.raises(NoReplyError, match="clearway/nobody/world"):
            commander.world()
        with pytest.raises(NoReplyError):
            commander.wait_alive(timeout=0.5)
    finally:
        session.close()


@pytest.fixture
def pair() -> Any:
    """Two connected peer sessions: (client side, daemon side)."""
    from conftest import endpoint, free_port

    ep = endpoint(free_port())
    server = open_session(listen=[ep])
    client = open_session(connect=[ep])
    time.sleep(0.3)
    yield client, server
    client.close()
    server.close()


def test_perception_publishes_and_answers_gets_with_the_latest_scene(pair: Any) -> None:
    client, server = pair
    keys = Keys("justin")
    got: list[dict[str, Any]] = []
    deleted: list[str] = []

    def on_sample(sample: Any) -> None:
        if sample.kind == zenoh.SampleKind.DELETE:
            deleted.append(str(sample.key_expr))
        else:
            got.append({"key": str(sample.key_expr), "doc": json.loads(sample.payload.to_bytes())})

    sub = server.declare_subscriber("clearway/justin/perception/**", on_sample)
    time.sleep(0.2)
    publisher = PerceptionPublisher(client)
    try:
        assert list(server.get(keys.scene, timeout=1.0)) == []
        fixture = load_fixture("paper-exp1")
        publisher.publish_scene(fixture)
        wait_until(lambda: len(got) == 1, 5, "the scene put")
        assert got[0]["key"] == keys.scene
        assert got[0]["doc"] == fixture["scene"]
        publisher.upsert({"id": "new", "label": "cup", "position": [0.5, 0.3, 0.0],
                          "shape": {"type": "cylinder", "radius": 0.03, "height": 0.1}})
        publisher.delete("0")
        wait_until(lambda: len(got) == 2 and len(deleted) == 1, 5, "upsert and delete")
        assert got[1]["key"] == keys.object("new")
        assert deleted == [keys.object("0")]
        replies = list(server.get(keys.scene, timeout=5.0))
        assert len(replies) == 1
        latest = json.loads(replies[0].ok.payload.to_bytes())
        assert sorted(o["id"] for o in latest["objects"]) == ["1", "2", "T", "new"]
    finally:
        publisher.close()
        sub.undeclare()


def _plan(plan_id: str, steps: list[dict[str, Any]]) -> dict[str, Any]:
    return dict(PLAN, plan_id=plan_id, steps=steps)


REMOVE_1 = {"action": "remove", "object": "1", "arm": "right", "sector": 9, "phi": 0.829, "p": 0.001,
            "place": [0.4, -0.6], "waypoints": []}
REMOVE_2 = {"action": "remove", "object": "2", "arm": "right", "sector": 11, "phi": 1.0, "p": 0.002,
            "place": [0.75, -0.25], "waypoints": []}
GRASP_T = {"action": "grasp", "object": "T", "arm": "right", "sector": 10, "phi": 0.916, "p": 0.0059, "waypoints": []}


def test_sim_world_applies_steps() -> None:
    world = SimWorld.from_scene(load_fixture("paper-exp1"))
    world.apply(REMOVE_1)
    assert world.objects["1"]["position"][:2] == [0.4, -0.6]
    world.apply(GRASP_T)
    assert "T" not in world.objects and world.held["right"]["id"] == "T"
    assert [o["id"] for o in world.scene()["objects"]] == ["0", "1", "2"]
    with pytest.raises(KeyError):
        world.apply(GRASP_T)


def test_executor_runs_plans_and_fails_the_injected_step(pair: Any) -> None:
    client, server = pair
    keys = Keys("justin")
    feedback: list[dict[str, Any]] = []
    scenes: list[dict[str, Any]] = []
    lock = threading.Lock()

    def on_feedback(sample: Any) -> None:
        with lock:
            feedback.append(json.loads(sample.payload.to_bytes()))

    def on_scene(sample: Any) -> None:
        with lock:
            scenes.append(json.loads(sample.payload.to_bytes()))

    subs = [server.declare_subscriber(keys.feedback, on_feedback), server.declare_subscriber(keys.scene, on_scene)]
    executor = ExecutorSim(client, scene=load_fixture("paper-exp1"), failures=[FailureInjection(0, 1, "slipped")])
    try:
        time.sleep(0.3)
        server.put(keys.plan("a"), json.dumps(_plan("a", [REMOVE_1, REMOVE_2, GRASP_T])))
        executor.wait_for(1, timeout=10)
        wait_until(lambda: len(feedback) == 4, 5, "four feedback messages")
        assert [(f["plan_id"], f["step"], f["event"]) for f in feedback] == [
            ("a", 0, "started"), ("a", 0, "succeeded"), ("a", 1, "started"), ("a", 1, "failed")]
        assert feedback[-1]["message"] == "slipped"
        # A replan from the new state: only the remaining removal and the grasp.
        server.put(keys.plan("b"), json.dumps(_plan("b", [REMOVE_2, GRASP_T])))
        records = executor.wait_for(2, timeout=10)
        assert [(r.plan_id, r.outcome, r.steps_done) for r in records] == [("a", "failed", 1), ("b", "done", 2)]
        wait_until(lambda: len(scenes) == 3, 5, "three republished scenes")
        last = scenes[-1]
        positions = {o["id"]: o["position"][:2] for o in last["objects"]}
        original = {o["id"]: o["position"][:2] for o in load_fixture("paper-exp1")["scene"]["objects"]}
        assert positions == {"0": original["0"], "1": [0.4, -0.6], "2": [0.75, -0.25]}
        wait_until(lambda: len(feedback) == 4 + 4, 5, "the second plan's feedback")
        assert [f["event"] for f in feedback[4:]] == ["started", "succeeded"] * 2
        assert executor.world is not None and executor.world.held["right"]["id"] == "T"
        # A status put of `superseded` stops a plan; an infeasible plan is skipped.
        server.put(keys.plan("c"), json.dumps(dict(_plan("c", []), status="infeasible")))
        assert executor.wait_for(3, timeout=10)[-1].outcome == "skipped"
    finally:
        executor.close()
        for s in subs:
            s.undeclare()


def test_executor_stops_a_superseded_plan(pair: Any) -> None:
    client, server = pair
    keys = Keys("justin")
    executor = ExecutorSim(client, scene=load_fixture("paper-exp1"), step_delay=0.3, republish_scene=False)
    try:
        time.sleep(0.3)
        server.put(keys.plan("a"), json.dumps(_plan("a", [REMOVE_1, REMOVE_2, GRASP_T])))
        time.sleep(0.15)
        server.put(keys.plan_status("a"), json.dumps({"plan_id": "a", "state": "superseded", "world_revision": 4}))
        record = executor.wait_for(1, timeout=10)[0]
        assert record.outcome == "superseded" and record.steps_done == 1
    finally:
        executor.close()


def test_failure_injection_counts_negative_steps_from_the_end() -> None:
    last = FailureInjection(0, -1)
    assert last.fails(0, 2, 3) and not last.fails(0, 1, 3) and not last.fails(1, 2, 3)
    second = FailureInjection(1, 1)
    assert second.fails(1, 1, 3) and not second.fails(0, 1, 3)
