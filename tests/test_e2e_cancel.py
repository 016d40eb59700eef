"""Cancelling plans on `plans/{plan_id}/cancel` against the real daemon: a waiting plan is
withdrawn, an executing one stopped (the executor stops too, and the world keeps the steps
reported done), the arms are free again; bad cancels are answered or rejected with a reason.

Each test has a daemon of its own: its plans stay in no other test's way."""

from __future__ import annotations

import json
import threading
from collections.abc import Callable
from typing import Any

import pytest
import zenoh
from conftest import JSON, DaemonClients, Rejections, StatusLog, approx_abs, load_fixture, publish_and_wait, wait_until

from clearway import Commander, DaemonError, ExecutorSim
from clearway.cli import main
from clearway.keys import Keys

KEYS = Keys("justin")
GRASP_T_RIGHT = "grasp the green bottle with the right hand"
WAIT = 10.0
"""Seconds any one wait of these tests may take."""

Validate = Callable[[str, Any], None]


class FeedbackLog:
    """Every feedback message put on `executor/feedback` (by the executor of the test)."""

    def __init__(self, session: zenoh.Session) -> None:
        self.lock = threading.Lock()
        self.messages: list[dict[str, Any]] = []
        self.sub = session.declare_subscriber(KEYS.feedback, self._on)

    def _on(self, sample: zenoh.Sample) -> None:
        with self.lock:
            self.messages.append(json.loads(sample.payload.to_bytes()))

    def events(self, plan_id: str) -> list[tuple[int, str]]:
        with self.lock:
            return [(m["step"], m["event"]) for m in self.messages if m["plan_id"] == plan_id]


class PlanIds:
    """The ids of every plan the daemon publishes."""

    def __init__(self, session: zenoh.Session) -> None:
        self.lock = threading.Lock()
        self.ids: list[str] = []
        self.sub = session.declare_subscriber(KEYS.plans_wildcard, self._on)

    def _on(self, sample: zenoh.Sample) -> None:
        with self.lock:
            self.ids.append(json.loads(sample.payload.to_bytes())["plan_id"])


@pytest.fixture
def statuses(fresh_daemon: DaemonClients) -> Any:
    log = StatusLog(fresh_daemon.session)
    yield log
    log.sub.undeclare()


@pytest.fixture
def own_rejections(fresh_daemon: DaemonClients) -> Any:
    log = Rejections(fresh_daemon.session, "justin")
    yield log
    log.close()


def _ready_plan(commander: Commander, statuses: StatusLog, text: str = GRASP_T_RIGHT) -> dict[str, Any]:
    """A feasible plan, once the daemon has published it `ready`."""
    plan = commander.command(text, checks="heuristic")
    assert plan["status"] == "ok" and plan["steps"], plan
    wait_until(lambda: "ready" in statuses.states(plan["plan_id"]), WAIT, "the plan ready")
    return plan


def _last_state(statuses: StatusLog, plan_id: str) -> str | None:
    last = statuses.last(plan_id)
    return None if last is None else last["state"]


def _raw_get(session: zenoh.Session, key: str, payload: str | bytes | None = None) -> list[zenoh.Reply]:
    kwargs: dict[str, Any] = {"timeout": WAIT}
    if payload is not None:
        kwargs["payload"] = payload
        kwargs["encoding"] = JSON
    return list(session.get(key, **kwargs))


def _error_body(session: zenoh.Session, key: str, payload: str | bytes | None, validate: Validate) -> dict[str, Any]:
    """The daemon's one error reply to a get on `key`, checked against error.json."""
    replies = _raw_get(session, key, payload)
    assert len(replies) == 1, (key, replies)
    error = replies[0].err
    assert error is not None, f"{key} {payload!r}: answered with {replies[0].ok.payload.to_bytes()!r}, not an error"
    body = json.loads(error.payload.to_bytes())
    validate("error", body)
    return body


def _rejection_of(rejections: Rejections, seen: int, key: str) -> dict[str, Any]:
    """The first rejection after the first `seen` that names `key`."""
    found: list[dict[str, Any]] = []

    def arrived() -> bool:
        with rejections._lock:
            found[:] = [r for r in rejections.messages[seen:] if r.get("key") == key]
        return bool(found)

    wait_until(arrived, WAIT, f"a rejection naming {key}")
    return found[0]


def test_a_ready_plan_is_withdrawn_and_takes_no_feedback_afterwards(
    fresh_daemon: DaemonClients, statuses: StatusLog, own_rejections: Rejections, validate: Validate
) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    world = publish_and_wait(perception, commander, load_fixture("paper-exp1"))
    plan = _ready_plan(commander, statuses)
    plan_id = plan["plan_id"]

    status = commander.cancel(plan_id, "the operator changed their mind", timeout=WAIT)
    validate("plan_status", status)
    assert status["plan_id"] == plan_id and status["state"] == "failed", status
    assert status["message"] == "cancelled: the operator changed their mind; it had not started", status
    assert status["world_revision"] == world["revision"], status
    # The same status is published on the plan's status key.
    wait_until(lambda: statuses.last(plan_id) == status, WAIT, "the cancel status published")
    assert statuses.states(plan_id).count("failed") == 1

    # Its feedback is refused from now on, and changes nothing.
    seen = own_rejections.count()
    session.put(KEYS.feedback, json.dumps({"plan_id": plan_id, "step": 0, "event": "started"}), encoding=JSON)
    rejection = _rejection_of(own_rejections, seen, KEYS.feedback)
    validate("rejection", rejection)
    assert rejection["error"]["code"] == "invalid_value" and plan_id in rejection["error"]["message"], rejection
    assert rejection["plan_id"] == plan_id and "executor" not in rejection, rejection
    assert "executing" not in statuses.states(plan_id), statuses.states(plan_id)
    after = commander.world()
    assert after["revision"] == world["revision"] and after["objects"] == world["objects"]
    assert not after.get("held")

    # A finished plan has nothing left to cancel, and the refusal changes nothing either.
    with pytest.raises(DaemonError) as info:
        commander.cancel(plan_id, timeout=WAIT)
    assert info.value.code == "invalid_value" and "nothing to cancel" in info.value.message, info.value
    assert plan_id in info.value.message and info.value.key == KEYS.plan_cancel(plan_id)
    validate("error", {"code": info.value.code, "message": info.value.message})
    assert statuses.states(plan_id).count("failed") == 1, statuses.states(plan_id)


def test_an_executing_plan_is_stopped_and_its_arm_freed(
    fresh_daemon: DaemonClients, statuses: StatusLog, validate: Validate
) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    fixture = load_fixture("paper-exp1")
    world0 = publish_and_wait(perception, commander, fixture)
    original = {o["id"]: o["position"][:2] for o in world0["objects"]}
    feedback = FeedbackLog(session)
    plans = PlanIds(session)
    try:
        with ExecutorSim(session, step_delay=1.0) as executor:
            plan = commander.command(GRASP_T_RIGHT, checks="heuristic")
            plan_id, steps = plan["plan_id"], plan["steps"]
            assert plan["status"] == "ok" and len(steps) >= 2 and steps[0]["action"] == "remove", plan
            first = steps[0]

            # Cancelled during the second step: once the daemon's world has the first step's effect.
            def first_step_in_the_world() -> bool:
                objects = {o["id"]: o for o in commander.world()["objects"]}
                return objects[first["object"]]["position"][:2] == [approx_abs(c) for c in first["place"]]

            wait_until(lambda: (0, "succeeded") in feedback.events(plan_id), WAIT, "the first step done")
            wait_until(first_step_in_the_world, WAIT, "the first step's effect in the daemon's world")
            assert "executing" in statuses.states(plan_id)
            status = commander.cancel(plan_id, timeout=WAIT)
            validate("plan_status", status)
            assert status["plan_id"] == plan_id and status["state"] == "failed", status
            assert status["message"] == (f"cancelled on request, after 1 of its {len(steps)} steps; "
                                         "the world keeps the effects of the steps reported done"), status

            record = executor.wait_for(1, timeout=WAIT)[0]
            assert (record.plan_id, record.outcome, record.steps_done) == (plan_id, "cancelled", 1), record
            assert record.steps_done < len(steps)
            assert record.message == status["message"], record
            wait_until(lambda: statuses.last(plan_id) == status, WAIT, "the cancel status published")
            # The executor stopped within the second step: it never reported it done.
            assert feedback.events(plan_id) == [(0, "started"), (0, "succeeded"), (1, "started")], \
                feedback.events(plan_id)

            # The world keeps the first removal and nothing after it.
            world = commander.world()
            validate("world", world)
            on_table = {o["id"]: o["position"][:2] for o in world["objects"]}
            assert on_table[first["object"]] == [approx_abs(c) for c in first["place"]]
            assert on_table[steps[1]["object"]] == [approx_abs(c) for c in original[steps[1]["object"]]]
            assert "T" in on_table and not world.get("held"), world.get("held")

            # The right arm is free: a new command for it is planned (not `hand_occupied`) and run.
            again = commander.command(GRASP_T_RIGHT, checks="heuristic")
            assert again["status"] == "ok" and again["arms"] == ["right"], again
            assert all(s["object"] != first["object"] for s in again["steps"]), "a removal done is redone"
            records = executor.wait_for(2, timeout=60)
        # No replan of the cancelled plan came in between, nor after.
        assert [(r.plan_id, r.outcome) for r in records] == [(plan_id, "cancelled"), (again["plan_id"], "done")]
        with plans.lock:
            assert set(plans.ids) == {plan_id, again["plan_id"]}, plans.ids
        wait_until(lambda: _last_state(statuses, again["plan_id"]) == "done", WAIT, "the new plan done")
        wait_until(lambda: bool(commander.world().get("held")), WAIT, "the bottle in the right hand")
        assert [(h["arm"], h["object"]["id"]) for h in commander.world()["held"]] == [("right", "T")]
        assert _last_state(statuses, plan_id) == "failed"
    finally:
        feedback.sub.undeclare()
        plans.sub.undeclare()


def test_puts_bad_payloads_and_unknown_plans(
    fresh_daemon: DaemonClients, statuses: StatusLog, own_rejections: Rejections, validate: Validate
) -> None:
    session, perception, commander = fresh_daemon.session, fresh_daemon.perception, fresh_daemon.commander
    publish_and_wait(perception, commander, load_fixture("paper-exp1"))
    plan = _ready_plan(commander, statuses)
    plan_id = plan["plan_id"]
    key = KEYS.plan_cancel(plan_id)

    # Refused gets leave the plan waiting.
    for payload, code, words in [
        ("{", "malformed_payload", ""),
        ('{"reason": "x", "extra": 1}', "malformed_payload", "extra"),
        ('{"reason": 5}', "malformed_payload", ""),
        ("null", "malformed_payload", ""),
    ]:
        body = _error_body(session, key, payload, validate)
        assert body["code"] == code and words in body["message"], (payload, body)
    body = _error_body(session, KEYS.plan_cancel_wildcard, None, validate)
    assert body["code"] == "invalid_value" and "a cancel names one plan" in body["message"], body
    body = _error_body(session, KEYS.plan_cancel("no-such-plan"), None, validate)
    assert body["code"] == "invalid_value" and 'there is no plan "no-such-plan"' in body["message"], body
    with pytest.raises(DaemonError) as info:
        commander.cancel("no-such-plan", "x", timeout=WAIT)
    assert info.value.code == "invalid_value" and "no-such-plan" in info.value.message
    assert statuses.states(plan_id)[-1] == "ready", statuses.states(plan_id)

    # Refused puts are reported on `rejected`, naming the key.
    for bad_key, payload, code in [
        (KEYS.plan_cancel("no-such-plan"), "", "invalid_value"),
        (key, "{", "malformed_payload"),
        (key, '{"reason": "x", "extra": 1}', "malformed_payload"),
    ]:
        seen = own_rejections.count()
        session.put(bad_key, payload, encoding=JSON)
        rejection = _rejection_of(own_rejections, seen, bad_key)
        validate("rejection", rejection)
        assert rejection["error"]["code"] == code, (bad_key, payload, rejection)
        # The refused cancel's plan is named, as its key names it.
        assert rejection["plan_id"] == bad_key.split("/")[-2], rejection
    assert statuses.states(plan_id)[-1] == "ready", statuses.states(plan_id)

    # A put cancels as a get does, without a reply.
    session.put(key, json.dumps({"reason": "by put"}), encoding=JSON)
    wait_until(lambda: _last_state(statuses, plan_id) == "failed", WAIT, "the put's cancel status")
    status = statuses.last(plan_id)
    validate("plan_status", status)
    assert status["message"] == "cancelled: by put; it had not started", status
    # An empty put cancels too (without a reason); a second put on a finished plan is refused.
    other = _ready_plan(commander, statuses, "grasp the red can with the left hand")
    session.put(KEYS.plan_cancel(other["plan_id"]), b"", encoding=JSON)
    wait_until(lambda: _last_state(statuses, other["plan_id"]) == "failed", WAIT, "the empty put's cancel status")
    assert statuses.last(other["plan_id"])["message"] == "cancelled on request; it had not started"
    seen = own_rejections.count()
    session.put(key, b"", encoding=JSON)
    rejection = _rejection_of(own_rejections, seen, key)
    assert rejection["error"]["code"] == "invalid_value" and "nothing to cancel" in rejection["error"]["message"]
    assert statuses.states(plan_id).count("failed") == 1, statuses.states(plan_id)


def test_a_json_array_is_no_cancel(fresh_daemon: DaemonClients, statuses: StatusLog, validate: Validate) -> None:
    publish_and_wait(fresh_daemon.perception, fresh_daemon.commander, load_fixture("paper-exp1"))
    plan_id = _ready_plan(fresh_daemon.commander, statuses)["plan_id"]
    for payload in ('["wrong bottle"]', "[]"):
        body = _error_body(fresh_daemon.session, KEYS.plan_cancel(plan_id), payload, validate)
        assert body["code"] == "malformed_payload" and "must be a JSON object" in body["message"], body
    assert statuses.last(plan_id)["state"] == "ready", "a refused cancel leaves the plan waiting"


def test_the_cli_cancels_and_reports_a_refusal(
    fresh_daemon: DaemonClients, statuses: StatusLog, validate: Validate, capsys: pytest.CaptureFixture[str]
) -> None:
    perception, commander = fresh_daemon.perception, fresh_daemon.commander
    publish_and_wait(perception, commander, load_fixture("paper-exp1"))
    plan_id = _ready_plan(commander, statuses)["plan_id"]
    common = ["--connect", fresh_daemon.daemon.listen[0], "--timeout", str(WAIT)]
    assert main(["cancel", plan_id, "--reason", "wrong bottle", *common]) == 0
    out = capsys.readouterr().out
    printed = json.loads(out)
    validate("plan_status", printed)
    assert printed["plan_id"] == plan_id and printed["state"] == "failed", printed
    assert printed["message"] == "cancelled: wrong bottle; it had not started", printed
    wait_until(lambda: statuses.last(plan_id) == printed, WAIT, "the cancel status published")
    assert main(["cancel", plan_id, *common]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("clearway: invalid_value: ") and "nothing to cancel" in captured.err, captured.err
    assert "Traceback" not in captured.err
