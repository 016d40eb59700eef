"""The world model stays one the planner can use: object updates are checked against the
world's own table, an executed step that would put an object off the table is not applied, a
hand that holds an object takes no part in later plans, and a command names one robot.

Each test has a daemon of its own, since each changes the world in its own way."""

from __future__ import annotations

import copy
import json
from typing import Any

from conftest import DaemonClients, Rejections, load_fixture, publish_and_wait, wait_until

from clearway import DaemonError, ExecutorSim
from clearway.keys import Keys

KEYS = Keys("justin")


def _cup(object_id: str, x: float, y: float) -> dict[str, Any]:
    return {"id": object_id, "label": "cup", "attributes": {"color": "blue"}, "movable": True,
            "position": [x, y, 0.0], "shape": {"type": "cylinder", "radius": 0.03, "height": 0.1}}


def _scene(table_x: list[float], table_y: list[float], extra: list[dict[str, Any]]) -> dict[str, Any]:
    scene = copy.deepcopy(load_fixture("paper-exp1")["scene"])
    scene["table"] = {"x": table_x, "y": table_y, "thickness": 0.05}
    scene["objects"] += extra
    return scene


def test_object_updates_are_checked_against_the_worlds_table(fresh_daemon: DaemonClients) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    rejections = Rejections(session, "justin")
    try:
        # A table larger than the default one: an update beyond the default table is accepted.
        publish_and_wait(perception, commander, _scene([0.3, 1.5], [-0.8, 0.8], [_cup("a", 1.3, 0.0)]))
        before = commander.world()["revision"]
        session.put(KEYS.object("c"), json.dumps(_cup("c", 1.3, 0.3)))
        wait_until(lambda: any(o["id"] == "c" for o in commander.world()["objects"]), 10, "the update of c applied")
        assert commander.world()["revision"] == before + 1
        # A smaller table: an update beyond it is refused, and the world stays plannable.
        world = publish_and_wait(perception, commander, _scene([0.3, 0.7], [-0.8, 0.8], []))
        seen = rejections.count()
        session.put(KEYS.object("b"), json.dumps(_cup("b", 1.0, 0.0)))
        rejection = rejections.wait_new(seen)
        assert rejection["key"] == KEYS.object("b") and rejection["error"]["code"] == "invalid_value", rejection
        assert "not on the table" in rejection["error"]["message"], rejection
        assert commander.world()["revision"] == world["revision"]
        plan = commander.command("grasp the green bottle with the right hand", checks="heuristic")
        assert plan["status"] == "ok" and plan["target"] == "T"
    finally:
        rejections.close()


def test_a_placement_off_a_remeasured_table_leaves_the_object_where_perception_saw_it(fresh_daemon: DaemonClients) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    publish_and_wait(perception, commander, fixture)
    plan = commander.command(fixture["request"]["command"], checks="heuristic")
    first = plan["steps"][0]
    assert plan["status"] == "ok" and first["action"] == "remove", plan["steps"]
    moved, place = first["object"], first["place"]
    ys = [o["position"][1] for o in fixture["scene"]["objects"]]
    assert place[1] < min(ys) - 0.05, "the test needs a placement in front of every object"
    rejections = Rejections(session, "justin")
    session.put(KEYS.feedback, json.dumps({"plan_id": plan["plan_id"], "step": 0, "event": "started"}))
    # Perception measures the table again while the step runs: the placement is now off it.
    narrower = _scene([0.3, 1.1], [(place[1] + min(ys)) / 2, 0.8], [])
    world = publish_and_wait(perception, commander, narrower)
    session.put(KEYS.feedback, json.dumps({"plan_id": plan["plan_id"], "step": 0, "event": "succeeded"}))
    perceived = next(o["position"] for o in narrower["objects"] if o["id"] == moved)
    # The feedback is taken (the plan goes on) but the move is not applied, and the executor
    # is told so.
    told = rejections.wait_new(0)
    rejections.close()
    assert told["key"] == KEYS.feedback and "the step counts, but its effect is not applied" in told["error"]["message"], told
    assert "off the table" in told["error"]["message"], told
    wait_until(lambda: commander.world()["revision"] == world["revision"], 5, "the world unchanged")
    after = commander.world()
    assert next(o["position"] for o in after["objects"] if o["id"] == moved) == perceived
    replan = commander.command(f"grasp {moved}", checks="heuristic")
    assert replan["status"] in ("ok", "infeasible") and replan["target"] == moved


def test_a_hand_that_holds_an_object_takes_no_part_in_later_plans(fresh_daemon: DaemonClients) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    publish_and_wait(perception, commander, fixture)
    with ExecutorSim(session, scene=fixture, republish_scene=False) as executor:
        plan = commander.command(fixture["request"]["command"], checks="heuristic")
        assert plan["status"] == "ok" and plan["arms"] == ["right"]
        executor.wait_for(1, timeout=60)
    wait_until(lambda: bool(commander.world().get("held")), 20, "the target in the right hand")
    world = commander.world()
    assert [(h["arm"], h["object"]["id"]) for h in world["held"]] == [("right", "T")]
    try:
        commander.command("grasp the red can with the right hand", checks="heuristic")
        raise AssertionError("a grasp with the occupied hand was planned")
    except DaemonError as error:
        assert error.code == "hand_occupied", error
        assert 'the right hand holds "T"' in error.message, error.message
    other = commander.command("grasp the red can", checks="heuristic")
    assert other["arms"] == ["left"], other["arms"]
    assert all(step["arm"] == "left" for step in other["steps"]), other["steps"]
    # Nothing was lost: T is still in the hand.
    assert [(h["arm"], h["object"]["id"]) for h in commander.world()["held"]] == [("right", "T")]


def test_a_command_put_on_a_wildcard_is_refused(fresh_daemon: DaemonClients) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    rejections = Rejections(session, "justin")
    try:
        world = publish_and_wait(perception, commander, load_fixture("paper-exp1"))
        for key in ("clearway/*/command", "*/justin/command"):
            seen = rejections.count()
            session.put(key, "grasp the green bottle")
            rejection = rejections.wait_new(seen)
            assert rejection["key"] == key and rejection["error"]["code"] == "invalid_value", rejection
            assert KEYS.command in rejection["error"]["message"], rejection
        assert commander.world()["revision"] == world["revision"]
    finally:
        rejections.close()



def test_a_command_get_on_a_wildcard_is_refused_and_planned_nowhere(fresh_daemon: DaemonClients) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    world = publish_and_wait(perception, commander, load_fixture("paper-exp1"))
    statuses: list[str] = []
    sub = session.declare_subscriber(KEYS.plan_status_wildcard, lambda sample: statuses.append(str(sample.key_expr)))
    try:
        for key in ("clearway/*/command", "clearway/**/command"):
            replies = list(session.get(key, payload="grasp the green bottle", timeout=10.0))
            assert len(replies) == 1, (key, replies)
            error = replies[0].err
            assert error is not None, f"{key}: the command was answered with a plan"
            body = json.loads(error.payload.to_bytes())
            assert body["code"] == "invalid_value" and KEYS.command in body["message"], body
        # An exact key is still served, and only its plan has statuses.
        plan = commander.command("grasp the green bottle", checks="heuristic")
        wait_until(lambda: any(plan["plan_id"] in key for key in statuses), what="the exact command's plan status")
        assert all(plan["plan_id"] in key for key in statuses), statuses
        assert commander.world()["revision"] == world["revision"]
    finally:
        sub.undeclare()

NEAR_THE_BASE = {
    "objects": [
        {"id": "T", "label": "bottle", "attributes": {"color": "green"}, "position": [0.4732, 0.0414, 0.0],
         "shape": {"type": "cylinder", "radius": 0.035, "height": 0.25}},
        {"id": "0", "label": "can", "attributes": {"color": "red"}, "position": [0.3833, -0.193, 0.0],
         "shape": {"type": "cylinder", "radius": 0.03, "height": 0.12}},
        {"id": "1", "label": "jar", "attributes": {"color": "red"}, "position": [0.3063, -0.1289, 0.0],
         "shape": {"type": "cylinder", "radius": 0.05, "height": 0.16}},
        {"id": "2", "label": "mug", "attributes": {"color": "red"}, "position": [0.4042, -0.0626, 0.0],
         "shape": {"type": "cylinder", "radius": 0.045, "height": 0.11}},
    ],
    # A table that reaches under the robot, so that the placement lattice covers its base axis.
    "table": {"x": [-0.1, 0.6], "y": [-0.2, 0.2], "thickness": 0.05},
}


def test_no_placement_on_the_base_axis_and_the_executed_plan_leaves_a_plannable_world(fresh_daemon: DaemonClients) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    publish_and_wait(perception, commander, NEAR_THE_BASE)
    plan = commander.command("grasp the green bottle with the right hand", checks="heuristic")
    assert plan["status"] == "ok", plan.get("reason")
    removals = [s for s in plan["steps"] if s["action"] == "remove"]
    assert removals, "the test needs a plan with removals"
    assert all(abs(complex(*s["place"])) >= 0.01 for s in removals), [s["place"] for s in removals]
    for index in range(len(plan["steps"])):
        for event in ("started", "succeeded"):
            session.put(KEYS.feedback, json.dumps({"plan_id": plan["plan_id"], "step": index, "event": event}))
    wait_until(lambda: bool(commander.world().get("held")), 20, "the target in the hand")
    world = commander.world()
    for step in removals:
        assert next(o["position"][:2] for o in world["objects"] if o["id"] == step["object"]) == step["place"]
    after = commander.command("grasp the red can with the left hand", checks="heuristic")
    assert after["target"] == "0" and after["arms"] == ["left"]


def test_a_waiting_plan_whose_hand_fills_up_is_replanned(fresh_daemon: DaemonClients) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    scene = _scene([0.3, 1.1], [-0.8, 0.8], [])
    scene["objects"] = [_cup("y", 0.6, 0.3) | {"attributes": {"color": "yellow"}}, _cup("b", 0.6, -0.3)]
    publish_and_wait(perception, commander, scene)
    first = commander.command("grasp the yellow cup with the left hand", checks="heuristic")
    waiting = commander.command("grasp the blue cup with the left hand", checks="heuristic")
    assert first["status"] == waiting["status"] == "ok"
    statuses: list[dict[str, Any]] = []
    sub = session.declare_subscriber(KEYS.plan_status(waiting["plan_id"]), lambda s: statuses.append(json.loads(s.payload.to_bytes())))
    try:
        for event in ("started", "succeeded"):
            session.put(KEYS.feedback, json.dumps({"plan_id": first["plan_id"], "step": 0, "event": event}))
        wait_until(lambda: any(s["state"] == "superseded" for s in statuses), 20, "the waiting plan superseded")
    finally:
        sub.undeclare()
    superseded = next(s for s in statuses if s["state"] == "superseded")
    assert "hand" in superseded.get("message", ""), superseded
    # Its feedback is refused now, and the yellow cup stays in the hand.
    session.put(KEYS.feedback, json.dumps({"plan_id": waiting["plan_id"], "step": 0, "event": "started"}))
    world = commander.world()
    assert [(h["arm"], h["object"]["id"]) for h in world["held"]] == [("left", "y")]
