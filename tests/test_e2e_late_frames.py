"""Camera frames that arrive late, against the real daemon: a scene captured before an
executed step but delivered after it (stamps on one clock: the ExecutorSim stamps its feedback
with the wall clock) does not undo the step; where a late frame shows an object at a step's
placement, the frame's word is taken for the placed object (the world never holds two objects
in one place), while the other steps' effects stay. Per-object updates keep the same order by
their own stamps."""

from __future__ import annotations

import copy
import time
from typing import Any

from conftest import DaemonClients, Rejections, load_fixture, publish_and_wait, wait_until

from clearway import ExecutorSim


def _positions(world: dict[str, Any]) -> dict[str, list[float]]:
    return {o["id"]: o["position"] for o in world["objects"]}


def _executed_paper_exp1(clients: DaemonClients) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """paper-exp1 published as a frame stamped 2 s ago, its plan executed: (the frame, the
    plan, the world after it)."""
    frame = copy.deepcopy(load_fixture("paper-exp1")["scene"])
    frame["stamp"] = time.time() - 2.0
    publish_and_wait(clients.perception, clients.commander, frame)
    with ExecutorSim(clients.session) as executor:
        plan = clients.commander.command("grasp the green bottle with the right hand", checks="heuristic")
        assert plan["status"] == "ok" and len(plan["steps"]) == 3, plan
        records = executor.wait_for(1, timeout=60)
    assert records[0].outcome == "done", records
    wait_until(lambda: bool(clients.commander.world().get("held")), 10, "the bottle in the hand")
    return frame, plan, clients.commander.world()


def test_a_late_frame_does_not_undo_executed_steps(fresh_daemon: DaemonClients) -> None:
    frame, plan, done = _executed_paper_exp1(fresh_daemon)
    placed = _positions(done)
    removed = [s["object"] for s in plan["steps"] if s["action"] == "remove"]
    assert removed == ["1", "2"], plan["steps"]
    # The camera's frame of 1 s ago, captured before every step, arrives now; it also shows
    # that "0" was taken away meanwhile.
    late = copy.deepcopy(frame)
    late["stamp"] = frame["stamp"] + 1.0
    late["objects"] = [o for o in late["objects"] if o["id"] != "0"]
    fresh_daemon.perception.publish_scene(late)
    wait_until(lambda: "0" not in _positions(fresh_daemon.commander.world()), 10, "the late frame taken")
    world = fresh_daemon.commander.world()
    for object_id in removed:
        assert _positions(world)[object_id] == placed[object_id], (object_id, world["objects"])
    assert [(h["arm"], h["object"]["id"]) for h in world["held"]] == [("right", "T")], world["held"]
    # A frame captured now is perception's word: the bottle stands on the table again.
    now = copy.deepcopy(frame)
    now["stamp"] = time.time()
    fresh_daemon.perception.publish_scene(now)
    wait_until(lambda: not fresh_daemon.commander.world().get("held"), 10, "the fresh frame taken")
    assert _positions(fresh_daemon.commander.world())["1"] == next(o for o in frame["objects"] if o["id"] == "1")["position"]


def test_a_late_frame_that_collides_with_a_step_is_believed_for_that_object(fresh_daemon: DaemonClients) -> None:
    frame, plan, done = _executed_paper_exp1(fresh_daemon)
    place = plan["steps"][0]["place"]
    # The late frame shows a cup where the first removal put "1": keeping "1" there would put
    # two objects in one place, so the frame's word is taken for "1" alone.
    late = copy.deepcopy(frame)
    late["stamp"] = frame["stamp"] + 1.0
    late["objects"].append({"id": "cup_9", "label": "cup", "movable": True, "position": [place[0], place[1], 0.0],
                            "shape": {"type": "cylinder", "radius": 0.03, "height": 0.1}})
    fresh_daemon.perception.publish_scene(late)
    wait_until(lambda: "cup_9" in _positions(fresh_daemon.commander.world()), 10, "the late frame taken")
    world = fresh_daemon.commander.world()
    original = {o["id"]: o["position"] for o in frame["objects"]}
    assert _positions(world)["1"] == original["1"], world["objects"]
    assert _positions(world)["2"] == _positions(done)["2"], "the second removal stays"
    assert [(h["arm"], h["object"]["id"]) for h in world["held"]] == [("right", "T")], "the bottle stays in the hand"
    # The world stays one the planner takes.
    again = fresh_daemon.commander.command("grasp the red jar with the left hand", checks="heuristic")
    assert again["status"] in ("ok", "infeasible") and again["target"] == "1", again


def test_a_late_object_update_does_not_undo_executed_steps(fresh_daemon: DaemonClients) -> None:
    frame, plan, done = _executed_paper_exp1(fresh_daemon)
    seen_before = {o["id"]: o for o in frame["objects"]}
    rejections = Rejections(fresh_daemon.session, "justin")
    try:
        # The tracker's updates of "1" (removed) and of "T" (grasped), captured before the
        # steps, arrive after them: both are refused, and the world keeps the steps.
        for object_id, change in (("1", "moved it"), ("T", "put it in the right hand")):
            seen = rejections.count()
            fresh_daemon.perception.upsert({**seen_before[object_id], "stamp": frame["stamp"] + 0.5})
            rejection = rejections.wait_new(seen)
            assert rejection["key"].endswith(f"perception/objects/{object_id}"), rejection
            assert f"that {change}: the step's effect stands" in rejection["error"]["message"], rejection
        world = fresh_daemon.commander.world()
        assert _positions(world)["1"] == _positions(done)["1"], world["objects"]
        assert [(h["arm"], h["object"]["id"]) for h in world["held"]] == [("right", "T")], world["held"]
        assert world["revision"] == done["revision"], "nothing changed"
        # Seen after the steps, the object is perception's again: "1" stands where the
        # tracker saw it now, and the world answers it without the stamp.
        moved = {**seen_before["1"], "position": [0.95, -0.55, 0.0], "stamp": time.time()}
        fresh_daemon.perception.upsert(moved)
        wait_until(lambda: _positions(fresh_daemon.commander.world())["1"] == [0.95, -0.55, 0.0], 10, "the fresh update taken")
        assert all("stamp" not in o for o in fresh_daemon.commander.world()["objects"])
    finally:
        rejections.close()


def test_a_late_frame_whose_clashes_chain_keeps_the_grasp(fresh_daemon: DaemonClients) -> None:
    frame, plan, done = _executed_paper_exp1(fresh_daemon)
    first, second = (s["place"] for s in plan["steps"][:2])
    # The late frame shows "0" where the first removal put "1", and "1" where the second put
    # "2": "1" takes the frame's word, which lands it on "2", so "2" takes the frame's word
    # too. The grasp stays, and the world changes once.
    late = copy.deepcopy(frame)
    late["stamp"] = frame["stamp"] + 1.0
    for o in late["objects"]:
        if o["id"] == "0":
            o["position"] = [first[0], first[1], 0.0]
        if o["id"] == "1":
            o["position"] = [second[0], second[1], 0.0]
    fresh_daemon.perception.publish_scene(late)
    wait_until(lambda: _positions(fresh_daemon.commander.world())["0"][:2] == first, 10, "the late frame taken")
    world = fresh_daemon.commander.world()
    original = {o["id"]: o["position"] for o in frame["objects"]}
    assert _positions(world)["1"][:2] == second and _positions(world)["2"] == original["2"], world["objects"]
    assert [(h["arm"], h["object"]["id"]) for h in world["held"]] == [("right", "T")], "the bottle stays in the hand"
    assert world["revision"] == done["revision"] + 1, (world["revision"], done["revision"])
