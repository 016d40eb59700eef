"""The whole loop: command, plan, execution by ExecutorSim, feedback, world; and a replan.

Each test has a daemon of its own: the executor runs every plan it sees, so no plan of
another test may be waiting in the daemon (a world change would replan and republish it)."""

from __future__ import annotations

import json
import queue
import signal
import subprocess
import sys
import threading
import time
from typing import Any, Callable

import pytest
import zenoh
from conftest import DaemonClients, StatusLog, approx_abs, load_fixture, publish_and_wait, wait_until

from clearway import Commander, ExecutorSim, FailureInjection
from clearway.keys import Keys


@pytest.fixture
def statuses(fresh_daemon: DaemonClients) -> Any:
    log = StatusLog(fresh_daemon.session)
    yield log
    log.sub.undeclare()


def _assert_final_world(world: dict[str, Any], executed: list[dict[str, Any]], target: str) -> None:
    """The target in the hand of the arm that grasped it, every object moved by an executed
    removal at that removal's place."""
    on_table = {o["id"]: o for o in world["objects"]}
    assert target not in on_table
    grasp = executed[-1]
    assert grasp["action"] == "grasp" and grasp["object"] == target
    assert [(h["arm"], h["object"]["id"]) for h in world["held"]] == [(grasp["arm"], target)]
    for step in executed[:-1]:
        x, y = step["place"]
        assert on_table[step["object"]]["position"][:2] == [approx_abs(x), approx_abs(y)], step["object"]


class PlanLog:
    """Every plan the daemon publishes, by id."""

    def __init__(self, session: zenoh.Session) -> None:
        self.lock = threading.Lock()
        self.plans: dict[str, dict[str, Any]] = {}
        self.sub = session.declare_subscriber(Keys("justin").plans_wildcard, self._on)

    def _on(self, sample: zenoh.Sample) -> None:
        plan = json.loads(sample.payload.to_bytes())
        with self.lock:
            self.plans[plan["plan_id"]] = plan


REPUBLISH = pytest.mark.parametrize("republish", [True, False], ids=["scene republished", "feedback only"])
"""With `True` the executor also puts its world as the scene after each step, as perception
would see it; the daemon must then cope with a scene that no longer lists the grasped target
arriving next to (even before) the step's `succeeded` feedback."""


@REPUBLISH
def test_executor_runs_the_plan_to_the_target_in_hand(
    republish: bool, fresh_daemon: DaemonClients, statuses: StatusLog, validate: Callable[[str, Any], None]
) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    world0 = publish_and_wait(perception, commander, fixture)
    with ExecutorSim(session, scene=fixture, republish_scene=republish) as executor:
        plan = commander.command(fixture["request"]["command"], checks="heuristic")
        assert plan["status"] == "ok" and plan["target"] == "T"
        records = executor.wait_for(1, timeout=60)
        assert [(r.plan_id, r.outcome, r.steps_done) for r in records] == [(plan["plan_id"], "done", len(plan["steps"]))]
    wait_until(lambda: statuses.states(plan["plan_id"])[-1:] == ["done"], 20, "the plan's status done")
    states = statuses.states(plan["plan_id"])
    assert states[0] == "planning" and "ready" in states and "executing" in states, states
    for status in statuses.statuses:
        validate("plan_status", status)
    wait_until(lambda: bool(commander.world().get("held")), 20, "the target in the hand")
    world = commander.world()
    validate("world", world)
    _assert_final_world(world, plan["steps"], "T")
    assert world["revision"] > world0["revision"]


@REPUBLISH
def test_injected_failure_is_replanned_and_the_replan_succeeds(
    republish: bool, fresh_daemon: DaemonClients, statuses: StatusLog
) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    publish_and_wait(perception, commander, fixture)
    plans = PlanLog(session)
    try:
        with ExecutorSim(session, scene=fixture, republish_scene=republish, failures=[FailureInjection(0, -1, "gripper slipped")]) as executor:
            first = commander.command(fixture["request"]["command"], checks="heuristic")
            assert first["status"] == "ok"
            records = executor.wait_for(2, timeout=120)
    finally:
        plans.sub.undeclare()
    fail_at = len(first["steps"]) - 1
    assert (records[0].plan_id, records[0].outcome, records[0].steps_done) == (first["plan_id"], "failed", fail_at)
    second = records[1]
    assert second.plan_id != first["plan_id"]
    assert second.outcome == "done"

    def superseded() -> bool:
        last = statuses.last(first["plan_id"])
        return last is not None and last["state"] == "superseded"

    wait_until(superseded, 20, "the failed plan superseded")
    assert "failed" in statuses.states(first["plan_id"])
    assert statuses.last(first["plan_id"]).get("superseded_by") == second.plan_id
    wait_until(lambda: statuses.states(second.plan_id)[-1:] == ["done"], 20, "the replan done")
    replan = plans.plans[second.plan_id]
    assert replan["target"] == "T" and second.steps_done == len(replan["steps"])
    # Objects the first plan already moved are not moved again.
    moved = {s["object"] for s in first["steps"][:fail_at]}
    assert not moved & {s["object"] for s in replan["steps"][:-1]}
    wait_until(lambda: bool(commander.world().get("held")), 20, "the target in the hand")
    _assert_final_world(commander.world(), first["steps"][:fail_at] + replan["steps"], "T")


def _read_lines(stream: Any, into: "queue.Queue[str]") -> None:
    for line in stream:
        into.put(line)


def test_the_execute_cli_runs_plans_and_reports_each_as_it_ends(fresh_daemon: DaemonClients) -> None:
    """`clearway execute` as a user runs it, in a process of its own: it executes the plan of a
    command, prints a line when the plan is done (while it keeps running), and exits 0 on
    SIGINT with a count."""
    perception, commander = fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    publish_and_wait(perception, commander, fixture)
    connect = [arg for ep in fresh_daemon.daemon.listen for arg in ("--connect", ep)]
    proc = subprocess.Popen([sys.executable, "-m", "clearway.cli", *connect, "execute"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=_read_lines, args=(proc.stdout, lines), daemon=True).start()
    try:
        assert proc.stderr is not None
        ready = proc.stderr.readline()
        assert ready.startswith("clearway: executing the plans published on clearway/justin/plans/*"), ready
        # Its subscription reaches the daemon over a link of its own.
        time.sleep(0.5)
        plan = commander.command(fixture["request"]["command"], checks="heuristic")
        assert plan["status"] == "ok"
        line = lines.get(timeout=60)
        assert line == f"{plan['plan_id']}: done after {len(plan['steps'])} step(s)\n"
        assert proc.poll() is None, "it keeps running after a plan"
        wait_until(lambda: bool(commander.world().get("held")), 20, "the target in the hand")
        _assert_final_world(commander.world(), plan["steps"], "T")
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert err.strip().endswith("clearway: executed 1 plan(s)"), err


def _assert_the_left_arms_plan_takes_the_right_arm_at(commander: Commander, joints: dict[str, float]) -> None:
    """With the right hand holding, "grasp the cup" is planned for the left arm, and every
    waypoint of it has the right arm at `joints`."""
    cup = commander.command("grasp the cup", checks="full")
    assert cup["status"] == "ok" and [s["arm"] for s in cup["steps"]] == ["left"]
    def right_arm(values: dict[str, float]) -> dict[str, float]:
        return {j: v for j, v in values.items() if j.startswith("right_arm")}

    for w in cup["steps"][0]["waypoints"]:
        assert right_arm(w["joints"]) == right_arm(joints), w["name"]


def test_the_holding_arm_stays_where_its_grasp_left_it(fresh_daemon: DaemonClients, validate: Callable[[str, Any], None]) -> None:
    """After a grasp the world keeps the holding arm's posture (the grasp's last waypoint)
    and where the object hangs; the other arm's next plan takes the holding arm there."""
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("free")
    publish_and_wait(perception, commander, fixture)
    bottle = next(o for o in fixture["scene"]["objects"] if o["id"] == "bottle_1")
    with ExecutorSim(session, scene=fixture) as executor:
        plan = commander.command("grasp the bottle with the right hand", checks="full")
        assert plan["status"] == "ok" and [s["action"] for s in plan["steps"]] == ["grasp"]
        assert [r.outcome for r in executor.wait_for(1, timeout=60)] == ["done"]
        wait_until(lambda: bool(commander.world().get("held")), 20, "the bottle in the hand")
        world = commander.world()
        validate("world", world)
        [held] = world["held"]
        waypoints = {w["name"]: w for w in plan["steps"][0]["waypoints"]}
        assert held["arm"] == "right" and held["hold"]["joints"] == waypoints["lift"]["joints"]
        rise = waypoints["lift"]["tcp"]["position"][2] - waypoints["grasp"]["tcp"]["position"][2]
        assert rise == approx_abs(0.05)
        # The executor reported the lift's joints: the hand is there to the IK's tolerance.
        assert held["hold"]["position"] == [approx_abs(v, 2e-4) for v in (bottle["position"][0], bottle["position"][1], bottle["position"][2] + rise)]

        _assert_the_left_arms_plan_takes_the_right_arm_at(commander, held["hold"]["joints"])
        assert [r.outcome for r in executor.wait_for(2, timeout=60)] == ["done", "done"]


def test_a_grasp_planned_heuristically_holds_where_the_executor_measured_the_arm(
    fresh_daemon: DaemonClients, validate: Callable[[str, Any], None]
) -> None:
    """A plan with heuristic checks has no joints; an executor that reports the joints it
    ended at gives the hold, and the other arm's next plan takes the holding arm there.
    Joints the robot lacks are refused, and the step waits."""
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    keys = Keys(fresh_daemon.daemon.robot)
    fixture = load_fixture("free")
    publish_and_wait(perception, commander, fixture)
    bottle = next(o for o in fixture["scene"]["objects"] if o["id"] == "bottle_1")
    # A real posture for the lift: the full plan's (not executed).
    full = commander.command("grasp the bottle with the right hand", checks="full")
    commander.cancel(full["plan_id"])
    plan = commander.command("grasp the bottle with the right hand", checks="heuristic")
    [step] = plan["steps"]
    [full_step] = full["steps"]
    assert step["sector"] == full_step["sector"] and all(not w["joints"] for w in step["waypoints"])
    lift = {w["name"]: w for w in full_step["waypoints"]}["lift"]
    grasp_tcp = {w["name"]: w for w in step["waypoints"]}["grasp"]["tcp"]["position"]

    rejections: queue.Queue[dict[str, Any]] = queue.Queue()
    refused = session.declare_subscriber(keys.rejected, lambda s: rejections.put(json.loads(s.payload.to_bytes())))
    time.sleep(0.3)

    def feedback(event: str, **extra: Any) -> None:
        session.put(keys.feedback, json.dumps({"plan_id": plan["plan_id"], "step": 0, "event": event, **extra}))

    feedback("started")
    feedback("succeeded", joints={"tail_joint": 0.0, **lift["joints"]})
    rejection = rejections.get(timeout=10)
    assert rejection["plan_id"] == plan["plan_id"] and '"tail_joint" is no joint' in rejection["error"]["message"], rejection
    assert not commander.world().get("held"), "the refused step is not applied"
    feedback("succeeded", joints=lift["joints"])
    wait_until(lambda: bool(commander.world().get("held")), 20, "the bottle in the hand")
    refused.undeclare()
    world = commander.world()
    validate("world", world)
    [held] = world["held"]
    assert held["arm"] == "right" and held["hold"]["joints"] == lift["joints"]
    moved = [bottle["position"][i] + lift["tcp"]["position"][i] - grasp_tcp[i] for i in range(3)]
    assert held["hold"]["position"] == [approx_abs(v, 2e-4) for v in moved]

    _assert_the_left_arms_plan_takes_the_right_arm_at(commander, lift["joints"])


def test_a_grasp_planned_heuristically_without_measured_joints_holds_where_ik_puts_the_arm(
    fresh_daemon: DaemonClients, validate: Callable[[str, Any], None]
) -> None:
    """A plan with heuristic checks has no joints, and this executor reports none: the daemon
    estimates the hold by the IK the full checks make, so the hold is the full plan's lift
    posture, and the other arm's next plan takes the holding arm there."""
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("free")
    publish_and_wait(perception, commander, fixture)
    bottle = next(o for o in fixture["scene"]["objects"] if o["id"] == "bottle_1")
    full = commander.command("grasp the bottle with the right hand", checks="full")
    commander.cancel(full["plan_id"])
    lift = {w["name"]: w for w in full["steps"][0]["waypoints"]}["lift"]
    with ExecutorSim(session, scene=fixture, report_joints=False) as executor:
        plan = commander.command("grasp the bottle with the right hand", checks="heuristic")
        [step] = plan["steps"]
        assert step["phi"] == full["steps"][0]["phi"] and all(not w["joints"] for w in step["waypoints"])
        assert [r.outcome for r in executor.wait_for(1, timeout=60)] == ["done"]
        wait_until(lambda: bool(commander.world().get("held")), 20, "the bottle in the hand")
        world = commander.world()
        validate("world", world)
        [held] = world["held"]
        arm = {j: v for j, v in lift["joints"].items() if j.startswith("right_arm_joint")}
        assert held["arm"] == "right" and held["hold"]["joints"] == arm
        grasp_tcp = {w["name"]: w for w in step["waypoints"]}["grasp"]["tcp"]["position"]
        moved = [bottle["position"][i] + lift["tcp"]["position"][i] - grasp_tcp[i] for i in range(3)]
        assert held["hold"]["position"] == [approx_abs(v, 2e-4) for v in moved]

        _assert_the_left_arms_plan_takes_the_right_arm_at(commander, arm)
        assert [r.outcome for r in executor.wait_for(2, timeout=60)] == ["done", "done"]
