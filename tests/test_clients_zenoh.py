"""Commander, PerceptionPublisher and ExecutorSim over real Zenoh sessions, against an
in-process stand-in of the daemon (no binary needed)."""

from __future__ import annotations

import json
import queue
import threading
import time
from typing import Any

import pytest
import zenoh
from conftest import FakeDaemon, load_fixture, wait_until

from clearway import Commander, DaemonError, ExecutorSim, FailureInjection, NoReplyError, PerceptionPublisher, open_session
from clearway.executor import HandOccupiedError, SimWorld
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


def _answer_world(server: zenoh.Session, keys: Keys, scene: dict[str, Any]) -> Any:
    """A stand-in of the daemon's `world` queryable (so the executor asks it to confirm starts)."""
    world = {"robot": "justin", "revision": 1, "table": {"x": [0.3, 1.1], "y": [-0.8, 0.8], "thickness": 0.05},
             "objects": scene["objects"]}

    def reply(query: Any) -> None:
        query.reply(keys.world, json.dumps(world))

    return server.declare_queryable(keys.world, reply)


def test_sim_world_refuses_a_grasp_into_a_full_hand() -> None:
    world = SimWorld.from_scene(load_fixture("paper-exp1"))
    world.apply(GRASP_T)
    grasp_0 = dict(GRASP_T, object="0")
    with pytest.raises(HandOccupiedError, match="right hand already holds 'T'"):
        world.apply(grasp_0)
    # Nothing was lost: T still in the hand, 0 still on the table.
    assert world.held["right"]["id"] == "T" and "0" in world.objects
    world.apply(dict(grasp_0, arm="left"))
    assert world.held["left"]["id"] == "0"


def test_sim_world_from_a_daemon_world_keeps_held_objects_and_the_table() -> None:
    scene = load_fixture("paper-exp1")["scene"]
    table = {"x": [0.3, 1.2], "y": [-0.8, 0.8], "thickness": 0.05}
    held = next(o for o in scene["objects"] if o["id"] == "T")
    world = SimWorld.from_world({"robot": "justin", "revision": 7, "table": table,
                                 "objects": [o for o in scene["objects"] if o["id"] != "T"],
                                 "held": [{"arm": "right", "object": held}]})
    assert world.held["right"]["id"] == "T" and "T" not in world.objects
    assert world.scene()["table"] == table and [o["id"] for o in world.scene()["objects"]] == ["0", "1", "2"]
    with pytest.raises(HandOccupiedError):
        world.apply(dict(GRASP_T, object="0"))


def _feedback_and_scenes(server: zenoh.Session, keys: Keys) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[Any]]:
    """Collects the executor's feedback and republished scenes on the daemon side."""
    feedback: list[dict[str, Any]] = []
    scenes: list[dict[str, Any]] = []
    subs = [server.declare_subscriber(keys.feedback, lambda s: feedback.append(json.loads(s.payload.to_bytes()))),
            server.declare_subscriber(keys.scene, lambda s: scenes.append(json.loads(s.payload.to_bytes())))]
    return feedback, scenes, subs


def test_executor_stops_a_plan_whose_start_is_refused(pair: Any) -> None:
    client, server = pair
    keys = Keys("justin")
    feedback, scenes, subs = _feedback_and_scenes(server, keys)
    refusals: queue.Queue[str | None] = queue.Queue()
    subs.append(server.declare_subscriber(
        keys.feedback, lambda s: refusals.put(json.loads(s.payload.to_bytes())["plan_id"])))

    def refuse() -> None:
        # As the daemon does for a hand another plan is executing with (from a thread, not the callback).
        while (plan_id := refusals.get()) is not None:
            server.put(keys.rejected, json.dumps({"key": keys.feedback, "plan_id": plan_id, "error": {
                "code": "hand_occupied",
                "message": f'plan "{plan_id}" uses the right arm, which plan "other" is executing; its start is refused'}}))

    thread = threading.Thread(target=refuse, daemon=True)
    thread.start()
    subs.append(_answer_world(server, keys, load_fixture("paper-exp1")["scene"]))
    executor = ExecutorSim(client)
    try:
        time.sleep(0.3)
        server.put(keys.plan("a"), json.dumps(_plan("a", [REMOVE_1, GRASP_T])))
        records = executor.wait_for(1, timeout=10)
        assert [(r.plan_id, r.outcome, r.steps_done) for r in records] == [("a", "refused", 0)]
        assert records[0].message is not None and records[0].message.startswith("hand_occupied: ")
        time.sleep(0.3)
        assert [(f["step"], f["event"]) for f in feedback] == [(0, "started")]
        assert scenes == []
        assert executor.world is not None and "T" in executor.world.objects and not executor.world.held
        assert executor.world.objects["1"]["position"][:2] != REMOVE_1["place"]
    finally:
        executor.close()
        refusals.put(None)
        thread.join(timeout=5)
        for s in subs:
            s.undeclare()


def test_executor_without_a_confirmed_start_stops_unless_told_not_to_ask(pair: Any) -> None:
    client, server = pair
    keys = Keys("justin")
    feedback, scenes, subs = _feedback_and_scenes(server, keys)
    subs.append(_answer_world(server, keys, load_fixture("paper-exp1")["scene"]))
    try:
        with ExecutorSim(client, confirm_timeout=0.5) as executor:
            time.sleep(0.3)
            server.put(keys.plan("a"), json.dumps(_plan("a", [REMOVE_1, GRASP_T])))
            record = executor.wait_for(1, timeout=10)[0]
            assert (record.outcome, record.steps_done) == ("refused", 0)
            assert "did not confirm" in (record.message or "")
        assert [f["event"] for f in feedback] == ["started"] and scenes == []
        with ExecutorSim(client, confirm_timeout=None) as executor:
            time.sleep(0.3)
            server.put(keys.plan("b"), json.dumps(_plan("b", [REMOVE_1, GRASP_T])))
            assert executor.wait_for(1, timeout=10)[0].outcome == "done"
    finally:
        for s in subs:
            s.undeclare()


def test_executor_reports_the_joints_a_step_ended_at(pair: Any, validate: Any) -> None:
    """`succeeded` carries the step's last waypoint's joints, as an executor reports what it
    measured; steps without joints (heuristic checks) and `started` carry none, and so does
    every step with `report_joints=False`."""
    client, server = pair
    keys = Keys("justin")
    feedback, scenes, subs = _feedback_and_scenes(server, keys)
    lift = {"name": "lift", "tcp": {"position": [0.5, -0.2, 0.1], "quaternion": [0.0, 0.0, 0.0, 1.0]},
            "joints": {"right_arm_joint1": 0.25, "right_arm_joint2": -0.5}}
    grasp = {"name": "grasp", "tcp": {"position": [0.5, -0.2, 0.05], "quaternion": [0.0, 0.0, 0.0, 1.0]},
             "joints": {"right_arm_joint1": 0.2, "right_arm_joint2": -0.5}}
    measured_grasp = dict(GRASP_T, waypoints=[grasp, lift])
    try:
        for report, plan_id in ((True, "a"), (False, "b")):
            with ExecutorSim(client, scene=load_fixture("paper-exp1"), confirm_timeout=None, report_joints=report) as executor:
                time.sleep(0.3)
                server.put(keys.plan(plan_id), json.dumps(_plan(plan_id, [REMOVE_1, REMOVE_2, measured_grasp])))
                assert executor.wait_for(1, timeout=10)[0].outcome == "done"
            wait_until(lambda: len([f for f in feedback if f["plan_id"] == plan_id]) == 6, 5, "six feedback messages")
        for f in feedback:
            validate("feedback", f)
        joints = [(f["plan_id"], f["step"], f["event"], f.get("joints")) for f in feedback]
        assert [j for j in joints if j[3] is not None] == [("a", 2, "succeeded", lift["joints"])], joints
    finally:
        for s in subs:
            s.undeclare()


def test_executor_fails_a_grasp_into_a_full_hand(pair: Any) -> None:
    client, server = pair
    keys = Keys("justin")
    feedback, scenes, subs = _feedback_and_scenes(server, keys)
    executor = ExecutorSim(client, scene=load_fixture("paper-exp1"))
    try:
        assert executor.world is not None
        executor.world.held["right"] = executor.world.objects.pop("0")
        time.sleep(0.3)
        server.put(keys.plan("a"), json.dumps(_plan("a", [GRASP_T])))
        record = executor.wait_for(1, timeout=10)[0]
        assert (record.outcome, record.steps_done) == ("failed", 0)
        wait_until(lambda: len(feedback) == 2, 5, "started and failed")
        assert [f["event"] for f in feedback] == ["started", "failed"]
        assert "right hand already holds '0'" in feedback[-1]["message"]
        assert scenes == [] and executor.world.held["right"]["id"] == "0" and "T" in executor.world.objects
    finally:
        executor.close()
        for s in subs:
            s.undeclare()


def test_commander_cancel_sends_the_reason_and_returns_the_status(pair: Any) -> None:
    client, server = pair
    keys = Keys("justin")
    received: list[tuple[str, bytes | None]] = []

    def answer(query: Any) -> None:
        # Replies at once, as the daemon does: a reply or an error, never a wait in the callback.
        key = str(query.key_expr)
        payload = None if query.payload is None else query.payload.to_bytes()
        received.append((key, payload))
        plan_id = key.split("/")[-2]
        if plan_id == "gone":
            query.reply_err(json.dumps({"code": "invalid_value",
                                        "message": 'plan "gone" is done already; there is nothing to cancel'}))
        else:
            query.reply(key, json.dumps({"plan_id": plan_id, "state": "failed", "world_revision": 5,
                                         "message": "cancelled on request; it had not started"}))

    queryable = server.declare_queryable(keys.plan_cancel_wildcard, answer)
    token = server.liveliness().declare_token(keys.alive)
    try:
        commander = Commander(client, timeout=10)
        commander.wait_alive(timeout=10)
        status = commander.cancel("p1")
        assert status == {"plan_id": "p1", "state": "failed", "world_revision": 5,
                          "message": "cancelled on request; it had not started"}
        assert received[-1] == ("clearway/justin/plans/p1/cancel", None)
        commander.cancel("p2", "the operator changed their mind")
        assert received[-1][0] == "clearway/justin/plans/p2/cancel"
        assert json.loads(received[-1][1] or b"") == {"reason": "the operator changed their mind"}
        with pytest.raises(DaemonError) as info:
            commander.cancel("gone")
        assert info.value.code == "invalid_value" and "nothing to cancel" in info.value.message
        assert info.value.key == "clearway/justin/plans/gone/cancel"
        with pytest.raises(ValueError):
            commander.cancel("a/b")
        assert len(received) == 3, "a bad plan id was sent"
    finally:
        token.undeclare()
        queryable.undeclare()


def test_commander_cancel_without_a_daemon_is_no_reply() -> None:
    session = open_session()
    try:
        with pytest.raises(NoReplyError, match="clearway/nobody/plans/p1/cancel"):
            Commander(session, robot="nobody", timeout=0.3).cancel("p1")
    finally:
        session.close()


def _failed_status(plan_id: str, message: str) -> str:
    return json.dumps({"plan_id": plan_id, "state": "failed", "world_revision": 4, "message": message})


def test_executor_stops_a_plan_the_daemon_fails_during_a_step(pair: Any) -> None:
    client, server = pair
    keys = Keys("justin")
    feedback, scenes, subs = _feedback_and_scenes(server, keys)
    executor = ExecutorSim(client, scene=load_fixture("paper-exp1"), step_delay=1.0)
    try:
        time.sleep(0.3)
        server.put(keys.plan("a"), json.dumps(_plan("a", [REMOVE_1, REMOVE_2, GRASP_T])))
        # Cancelled during step 1's delay: after step 0 succeeded and step 1 started.
        wait_until(lambda: [(f["step"], f["event"]) for f in feedback] == [(0, "started"), (0, "succeeded"),
                                                                          (1, "started")], 5, "step 1 started")
        cancelled_at = time.monotonic()
        server.put(keys.plan_status("a"), _failed_status("a", "cancelled on request, after 1 of its 3 steps"))
        record = executor.wait_for(1, timeout=10)[0]
        assert time.monotonic() - cancelled_at < 0.6, "the cancel did not cut the step's delay short"
        assert (record.plan_id, record.outcome, record.steps_done) == ("a", "cancelled", 1), record
        assert record.message == "cancelled on request, after 1 of its 3 steps"
        # Step 1 was neither applied nor reported: everything the executor sent came before
        # this marker, put on the same key after the record.
        client.put(keys.feedback, json.dumps({"plan_id": "marker", "step": 0, "event": "started"}))
        wait_until(lambda: feedback[-1:] and feedback[-1]["plan_id"] == "marker", 5, "the marker")
        assert [(f["step"], f["event"]) for f in feedback[:-1]] == [(0, "started"), (0, "succeeded"), (1, "started")]
        assert len(scenes) == 1
        assert executor.world is not None
        assert executor.world.objects["1"]["position"][:2] == REMOVE_1["place"]
        assert executor.world.objects["2"]["position"][:2] != REMOVE_2["place"]
        # The executor goes on with the next plan.
        server.put(keys.plan("b"), json.dumps(_plan("b", [REMOVE_2])))
        assert executor.wait_for(2, timeout=10)[-1].outcome == "done"
    finally:
        executor.close()
        for s in subs:
            s.undeclare()


def test_executor_does_not_start_a_plan_the_daemon_failed_before(pair: Any) -> None:
    client, server = pair
    keys = Keys("justin")
    feedback, scenes, subs = _feedback_and_scenes(server, keys)
    subs.append(_answer_world(server, keys, load_fixture("paper-exp1")["scene"]))
    executor = ExecutorSim(client)
    try:
        time.sleep(0.3)
        # Cancelled while it waited; the plan reaches this executor afterwards (a late delivery).
        server.put(keys.plan_status("a"), _failed_status("a", "cancelled: wrong bottle; it had not started"))
        wait_until(lambda: "a" in executor._failed_messages, 5, "the status at the executor")
        server.put(keys.plan("a"), json.dumps(_plan("a", [REMOVE_1, GRASP_T])))
        record = executor.wait_for(1, timeout=10)[0]
        assert (record.outcome, record.steps_done, record.message) == (
            "cancelled", 0, "cancelled: wrong bottle; it had not started")
        client.put(keys.feedback, json.dumps({"plan_id": "marker", "step": 0, "event": "started"}))
        wait_until(lambda: bool(feedback), 5, "the marker")
        assert [f["plan_id"] for f in feedback] == ["marker"] and scenes == []
    finally:
        executor.close()
        for s in subs:
            s.undeclare()


def test_a_failed_status_of_the_executors_own_failure_is_no_cancel(pair: Any) -> None:
    """The daemon publishes `failed` after the executor reported a failed step; a plan received
    again afterwards is tried (and refused by a daemon), not taken for a cancelled one."""
    client, server = pair
    keys = Keys("justin")
    feedback, scenes, subs = _feedback_and_scenes(server, keys)
    executor = ExecutorSim(client, scene=load_fixture("paper-exp1"), failures=[FailureInjection(0, 0, "slipped")],
                           confirm_timeout=None)
    try:
        time.sleep(0.3)
        plan = json.dumps(_plan("a", [REMOVE_1, GRASP_T]))
        server.put(keys.plan("a"), plan)
        assert executor.wait_for(1, timeout=10)[0].outcome == "failed"
        server.put(keys.plan_status("a"), _failed_status("a", "step 0 failed: slipped"))
        wait_until(lambda: "a" in executor._failed_messages, 5, "the status at the executor")
        server.put(keys.plan("a"), plan)
        assert executor.wait_for(2, timeout=10)[-1].outcome == "done"
    finally:
        executor.close()
        for s in subs:
            s.undeclare()
