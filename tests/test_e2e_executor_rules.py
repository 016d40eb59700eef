"""ExecutorSim against the real daemon's hand rules: a plan whose start the daemon refuses is
not carried on, and each plan starts from the daemon's world, so perception's changes between
plans survive the executor's scene republishes.

Each test has a daemon of its own: the executor runs every plan it sees."""

from __future__ import annotations

import json
from typing import Any

from conftest import DaemonClients, StatusLog, load_fixture, publish_and_wait, wait_until

from clearway import DaemonError, ExecutorSim, open_session
from clearway.keys import Keys

KEYS = Keys("justin")


def _far_cup(object_id: str) -> dict[str, Any]:
    """A cup far from paper-exp1's objects and from where its plans put them."""
    return {"id": object_id, "label": "cup", "attributes": {"color": "blue"}, "movable": True,
            "position": [1.0, 0.6, 0.0], "shape": {"type": "cylinder", "radius": 0.03, "height": 0.1}}


def _held(world: dict[str, Any]) -> list[tuple[str, str]]:
    return sorted((h["arm"], h["object"]["id"]) for h in world.get("held", []))


def _on_table(world: dict[str, Any]) -> set[str]:
    return {o["id"] for o in world["objects"]}


def test_a_second_plan_for_a_busy_right_hand_is_not_carried_on(fresh_daemon: DaemonClients) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    publish_and_wait(perception, commander, fixture)
    log = StatusLog(session)
    try:
        with ExecutorSim(session, step_delay=0.3) as executor:
            first = commander.command("grasp the green bottle with the right hand", checks="heuristic")
            assert first["status"] == "ok" and first["target"] == "T", first
            # Once the first plan has started, the daemon plans nothing more for the right arm;
            # a second plan made before that must not be carried on after it.
            second: dict[str, Any] | None
            try:
                second = commander.command("grasp the red can with the right hand", checks="heuristic")
                assert second["status"] == "ok" and second["arms"] == ["right"], second
            except DaemonError as error:
                assert error.code == "hand_occupied" and first["plan_id"] in error.message, error
                second = None
            wait_until(lambda: log.states(first["plan_id"])[-1:] == ["done"], 60, "the first plan done")
            # Every plan published so far (the second, and any replacement of it) is handled.
            records = executor.wait_for(1 if second is None else 2, timeout=60)
        by_id = {r.plan_id: r for r in records}
        assert by_id[first["plan_id"]].outcome == "done", records
        assert all(r.outcome != "done" for r in records if r.plan_id != first["plan_id"]), records
        world = commander.world()
        assert _held(world) == [("right", "T")], world.get("held")
        assert "0" in _on_table(world), sorted(_on_table(world))
        if second is not None:
            assert by_id[second["plan_id"]].outcome in ("refused", "superseded"), records
            assert by_id[second["plan_id"]].steps_done == 0, records
            assert "executing" not in log.states(second["plan_id"]), log.states(second["plan_id"])
    finally:
        log.sub.undeclare()


def test_a_plan_whose_start_is_refused_changes_nothing(fresh_daemon: DaemonClients) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    publish_and_wait(perception, commander, fixture)
    # Two plans for the right arm, made while it was free.
    other = commander.command("grasp the green bottle with the right hand", checks="heuristic")
    assert other["status"] == "ok" and other["arms"] == ["right"], other
    plan = commander.command("grasp the red can with the right hand", checks="heuristic")
    assert plan["status"] == "ok" and plan["arms"] == ["right"], plan
    log = StatusLog(session)
    scenes: list[Any] = []
    scene_sub = session.declare_subscriber(KEYS.scene, lambda s: scenes.append(s.payload.to_bytes()))
    try:
        # Another executor starts the first; the daemon now plans nothing new for the right arm.
        session.put(KEYS.feedback, json.dumps({"plan_id": other["plan_id"], "step": 0, "event": "started"}))
        wait_until(lambda: "executing" in log.states(other["plan_id"]), 10, "the other plan executing")
        before = commander.world()
        with ExecutorSim(session) as executor:
            # The second plan reaches this executor late (as after a reconnection).
            session.put(KEYS.plan(plan["plan_id"]), json.dumps(plan))
            record = executor.wait_for(1, timeout=30)[0]
        assert (record.plan_id, record.outcome, record.steps_done) == (plan["plan_id"], "refused", 0), record
        assert record.message is not None and record.message.startswith("hand_occupied: "), record.message
        assert other["plan_id"] in record.message, record.message
        assert scenes == [], "the executor republished a scene for a refused plan"
        after = commander.world()
        assert after["revision"] == before["revision"] and after["objects"] == before["objects"]
        assert not after.get("held")
        assert "executing" not in log.states(plan["plan_id"]), log.states(plan["plan_id"])
    finally:
        scene_sub.undeclare()
        log.sub.undeclare()


def _grasp_the_bottle_with_the_right_hand(commander: Any, executor: ExecutorSim) -> None:
    """The first plan of a test, executed: T ends in the right hand."""
    first = commander.command("grasp the green bottle with the right hand", checks="heuristic")
    assert first["status"] == "ok"
    assert executor.wait_for(1, timeout=60)[0].outcome == "done"
    wait_until(lambda: _held(commander.world()) == [("right", "T")], 20, "T in the right hand")


def test_an_object_perception_adds_between_plans_survives_the_next_plan(fresh_daemon: DaemonClients) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    publish_and_wait(perception, commander, fixture)
    with ExecutorSim(session, scene=fixture) as executor:
        _grasp_the_bottle_with_the_right_hand(commander, executor)
        # Another perception source sees a new cup, far from everything.
        session.put(KEYS.object("far"), json.dumps(_far_cup("far")))
        wait_until(lambda: "far" in _on_table(commander.world()), 10, "the new cup in the world")
        second = commander.command("grasp the red can with the left hand", checks="heuristic")
        assert second["status"] == "ok" and second["arms"] == ["left"], second
        records = executor.wait_for(2, timeout=60)
        assert [r.outcome for r in records] == ["done", "done"], records
    wait_until(lambda: len(_held(commander.world())) == 2, 20, "both hands full")
    world = commander.world()
    assert _held(world) == [("left", second["target"]), ("right", "T")]
    assert "far" in _on_table(world), sorted(_on_table(world))
    far = next(o for o in world["objects"] if o["id"] == "far")
    assert far["position"] == _far_cup("far")["position"]


def test_a_hand_emptied_by_perception_between_plans_grasps_again(fresh_daemon: DaemonClients) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    publish_and_wait(perception, commander, fixture)
    with ExecutorSim(session, scene=fixture) as executor:
        _grasp_the_bottle_with_the_right_hand(commander, executor)
        # T was handed over: perception deletes it, which empties the hand.
        session.delete(KEYS.object("T"))
        wait_until(lambda: not commander.world().get("held"), 10, "the right hand empty")
        second = commander.command("grasp the red can with the right hand", checks="heuristic")
        assert second["status"] == "ok" and second["arms"] == ["right"], second
        records = executor.wait_for(2, timeout=60)
        assert [(r.outcome, r.message) for r in records] == [("done", None), ("done", None)], records
    wait_until(lambda: bool(commander.world().get("held")), 20, "the can in the right hand")
    world = commander.world()
    assert _held(world) == [("right", second["target"])]
    assert "T" not in _on_table(world)


def test_two_executors_that_take_one_plan_run_it_once(fresh_daemon: DaemonClients) -> None:
    # Each executor on its own session, as two executor processes would be.
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    publish_and_wait(perception, commander, fixture)
    log = StatusLog(session)
    second_session = open_session(connect=fresh_daemon.daemon.listen)
    try:
        with ExecutorSim(session, name="left-station") as one, ExecutorSim(second_session, name="right-station") as two:
            plan = commander.command("grasp the green bottle with the right hand", checks="heuristic")
            records = one.wait_for(1, timeout=60) + two.wait_for(1, timeout=60)
        outcomes = sorted(r.outcome for r in records)
        assert outcomes == ["done", "refused"], records
        loser = next(r for r in records if r.outcome == "refused")
        assert loser.steps_done == 0 and "is executed by executor" in (loser.message or ""), loser
        wait_until(lambda: log.states(plan["plan_id"])[-1:] == ["done"], 30, "the plan done")
        executing = [s for s in log.statuses if s["plan_id"] == plan["plan_id"] and s["state"] == "executing"]
        assert len(executing) == 1 and executing[0]["executor"] in ("left-station", "right-station"), executing
        # The loser applied and republished nothing: the target is in the hand, the removed
        # objects at their spots.
        world = commander.world()
        assert _held(world) == [("right", "T")], world.get("held")
        removed = {s["object"]: s["place"] for s in plan["steps"] if s["action"] == "remove"}
        positions = {o["id"]: o["position"][:2] for o in world["objects"]}
        for object_id, place in removed.items():
            assert positions[object_id] == place, (object_id, positions[object_id], place)
    finally:
        log.sub.undeclare()
        second_session.close()
