"""The whole loop: command, plan, execution by ExecutorSim, feedback, world; and a replan.

Each test has a daemon of its own: the executor runs every plan it sees, so no plan of
another test may be waiting in the daemon (a world change would replan and republish it)."""

from __future__ import annotations

import json
import threading
from typing import Any, Callable

import pytest
import zenoh
from conftest import DaemonClients, approx_abs, load_fixture, publish_and_wait, wait_until

from clearway import ExecutorSim, FailureInjection
from clearway.keys import Keys


class StatusLog:
    """Every plan status the daemon publishes."""

    def __init__(self, session: zenoh.Session) -> None:
        self.lock = threading.Lock()
        self.statuses: list[dict[str, Any]] = []
        self.sub = session.declare_subscriber(Keys("justin").plan_status_wildcard, self._on)

    def _on(self, sample: zenoh.Sample) -> None:
        with self.lock:
            self.statuses.append(json.loads(sample.payload.to_bytes()))

    def states(self, plan_id: str) -> list[str]:
        with self.lock:
            return [s["state"] for s in self.statuses if s["plan_id"] == plan_id]

    def last(self, plan_id: str) -> dict[str, Any] | None:
        with self.lock:
            mine = [s for s in self.statuses if s["plan_id"] == plan_id]
        return mine[-1] if mine else None


@pytest.fixture
def statuses(fresh_daemon: DaemonClients) -> Any:
    log = StatusLog(fresh_daemon.session)
    yield log
    log.sub.undeclare()


def _assert_final_world(world: dict[str, Any], expect: dict[str, Any], target: str) -> None:
    on_table = {o["id"]: o for o in world["objects"]}
    assert target not in on_table
    assert [(h["arm"], h["object"]["id"]) for h in world["held"]] == [(expect["target"]["arm"], target)]
    for r in expect["removals"]:
        assert on_table[r["id"]]["position"][:2] == [approx_abs(r["place"][0]), approx_abs(r["place"][1])]


def test_executor_runs_the_plan_to_the_target_in_hand(
    fresh_daemon: DaemonClients, statuses: StatusLog, validate: Callable[[str, Any], None]
) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    world0 = publish_and_wait(perception, commander, fixture)
    with ExecutorSim(session, scene=fixture) as executor:
        plan = commander.command(fixture["request"]["command"], checks="heuristic")
        assert plan["status"] == "ok"
        records = executor.wait_for(1, timeout=60)
        assert [(r.plan_id, r.outcome, r.steps_done) for r in records] == [(plan["plan_id"], "done", 3)]
    wait_until(lambda: statuses.states(plan["plan_id"])[-1:] == ["done"], 20, "the plan's status done")
    assert statuses.states(plan["plan_id"])[0] in ("planning", "ready")
    for status in statuses.statuses:
        validate("plan_status", status)

    def finished() -> bool:
        return bool(commander.world().get("held"))

    wait_until(finished, 20, "the target in the hand")
    world = commander.world()
    validate("world", world)
    _assert_final_world(world, fixture["expect_heuristic"], "T")
    assert world["revision"] > world0["revision"]


def test_injected_failure_is_replanned_and_the_replan_succeeds(fresh_daemon: DaemonClients, statuses: StatusLog) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    publish_and_wait(perception, commander, fixture)
    with ExecutorSim(session, scene=fixture, failures=[FailureInjection(0, 1, "gripper slipped")]) as executor:
        first = commander.command(fixture["request"]["command"], checks="heuristic")
        assert [s["object"] for s in first["steps"]] == ["1", "2", "T"]
        records = executor.wait_for(2, timeout=120)
    assert records[0].plan_id == first["plan_id"] and records[0].outcome == "failed"
    second = records[1]
    assert second.plan_id != first["plan_id"]
    assert second.outcome == "done"
    assert second.steps_done == 2, "object 1 was already moved: the replan removes 2, then grasps"

    def superseded() -> bool:
        last = statuses.last(first["plan_id"])
        return last is not None and last["state"] == "superseded"

    wait_until(superseded, 20, "the failed plan superseded")
    assert statuses.last(first["plan_id"]).get("superseded_by") == second.plan_id
    wait_until(lambda: statuses.states(second.plan_id)[-1:] == ["done"], 20, "the replan done")
    wait_until(lambda: bool(commander.world().get("held")), 20, "the target in the hand")
    _assert_final_world(commander.world(), fixture["expect_heuristic"], "T")
