"""`ExecutorSim`: executes plans step by step against its own copy of the world."""

from __future__ import annotations

import copy
import json
import queue
import threading
import time
import uuid
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import orjson
import zenoh

from clearway.keys import Keys
from clearway.scene import Scene, load_scene

JSON = zenoh.Encoding.APPLICATION_JSON


@dataclass(frozen=True)
class FailureInjection:
    """Fail step `step` of the `plan_index`-th plan this executor receives (0 = the first)."""

    plan_index: int
    step: int
    """The step index; negative counts from the end (-1: the final grasp)."""
    message: str = "injected failure"

    def fails(self, plan_index: int, step: int, n_steps: int) -> bool:
        """Whether step `step` of a plan of `n_steps` steps, the `plan_index`-th received, fails."""
        wanted = self.step if self.step >= 0 else n_steps + self.step
        return plan_index == self.plan_index and step == wanted


class HandOccupiedError(ValueError):
    """A grasp into a hand that already holds another object."""


@dataclass
class SimWorld:
    """The executor's own world: objects on the table and objects held by a hand."""

    objects: dict[str, dict[str, Any]] = field(default_factory=dict)
    held: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Held objects by arm name."""
    extra: dict[str, Any] = field(default_factory=dict)
    """The scene's other fields (table, ...), republished as they came."""

    @classmethod
    def from_scene(cls, scene: Mapping[str, Any]) -> "SimWorld":
        """The world a scene describes, nothing held."""
        doc = load_scene(scene)
        objects = {str(o["id"]): o for o in doc["objects"]}
        extra = {k: v for k, v in doc.items() if k not in ("objects", "seq", "stamp")}
        return cls(objects=objects, extra=extra)

    @classmethod
    def from_world(cls, world: Mapping[str, Any]) -> "SimWorld":
        """The world a daemon's `world` reply describes, held objects included, so that a plan
        starts from what the daemon knows now (perception may have changed it since)."""
        scene: dict[str, Any] = {"objects": world["objects"]}
        if world.get("table") is not None:
            # Republished with the scene: a scene without a table would reset the daemon's.
            scene["table"] = world["table"]
        sim = cls.from_scene(scene)
        for held in world.get("held") or []:
            sim.held[str(held["arm"])] = copy.deepcopy(held["object"])
        return sim

    def scene(self) -> Scene:
        """The scene perception would see now: the table's objects, sorted by id."""
        doc: Scene = copy.deepcopy(self.extra)
        doc["objects"] = [copy.deepcopy(self.objects[k]) for k in sorted(self.objects)]
        return doc

    def apply(self, step: Mapping[str, Any]) -> None:
        """The effect of a succeeded step: a remove moves the object to `place`, a grasp takes
        the target off the table into the acting hand. Raises `KeyError` for an unknown object
        and `HandOccupiedError` for a grasp into a hand that holds another object (overwriting
        it would lose that object from this world and, once republished, from the daemon's)."""
        object_id = str(step["object"])
        if step.get("action") == "grasp":
            arm = str(step["arm"])
            held = self.held.get(arm)
            if held is not None and str(held.get("id")) != object_id:
                raise HandOccupiedError(
                    f"the {arm} hand already holds {held.get('id')!r}; it cannot grasp {object_id!r}"
                )
        if object_id not in self.objects:
            raise KeyError(f"object {object_id!r} is not on the table")
        if step["action"] == "remove":
            x, y = step["place"]
            obj = self.objects[object_id]
            obj["position"] = [float(x), float(y), obj["position"][2]]
        elif step["action"] == "grasp":
            self.held[str(step["arm"])] = self.objects.pop(object_id)
        else:
            raise ValueError(f"unknown action {step['action']!r}")


@dataclass
class ExecutionRecord:
    """What happened to one received plan."""

    plan_id: str
    outcome: str
    """`done`, `failed` (a step failed), `superseded` (stopped by a newer plan), `skipped`
    (infeasible or without steps), `refused` (the daemon refused its start, or did not confirm
    it in time: nothing was applied or republished), `cancelled` (the daemon published the plan
    `failed` without this executor having reported a failure, before or while it ran: a
    cancel, or an expiry; the step under way was not applied, and `steps_done` steps were)."""
    steps_done: int = 0
    message: str | None = None
    """Why a plan was refused, failed or cancelled (the daemon's status message), when known."""


class ExecutorSim:
    """Subscribes to `plans/*` and executes each plan step by step.

    Each plan starts from the daemon's world as it is then (a get on `world`, held objects
    included), so perception's changes since the last plan are not overwritten; with no daemon
    answering, the executor keeps its own copy (the `scene` given, or the last one).

    For each step it puts `started` on `executor/feedback`, applies the step to its own world
    (or puts `failed` when a `FailureInjection` says so), republishes its world as the scene
    (a grasped target is no longer on the table), then puts `succeeded`, with the joints the
    step's last waypoint gives when it has them (`report_joints`), as a real executor reports
    the posture it measured: a grasp's hold is then where those joints put the hand (the daemon
    refuses names the robot lacks and values off their limits). The daemon may refuse
    a plan's start (a hand it needs is busy or full): when a daemon answered the plan's world
    get, the executor waits after the first `started` until the plan's status is `executing`
    or a rejection names the plan, and stops with `refused` on a rejection or when neither
    came within `confirm_timeout`, without applying or republishing anything. With no daemon
    answering (a stand-in that publishes no statuses) nobody could refuse it, and it executes
    unconfirmed. Its feedback names it (`name`): when another executor started the plan first
    (the `executing` status names that one), the daemon refuses this one's feedback, and it
    stops with `refused`. A failed plan stops; the daemon replans and the new
    plan arrives like any other. A plan the daemon itself publishes as `failed` (cancelled on
    request, or expired) is stopped before its next step, or as soon as the status arrives
    during a step's delay, without applying or reporting that step; it is recorded as
    `cancelled`, and no replan follows. Plans, statuses and rejections are handed from the
    Zenoh callbacks to a worker thread, so no callback ever blocks.
    """

    def __init__(
        self,
        session: zenoh.Session,
        robot: str = "justin",
        *,
        scene: Mapping[str, Any] | None = None,
        failures: Iterable[FailureInjection] = (),
        step_delay: float = 0.0,
        republish_scene: bool = True,
        confirm_timeout: float | None = 5.0,
        name: str | None = None,
        report_joints: bool = True,
    ) -> None:
        """`confirm_timeout`: seconds to wait for the daemon to accept a plan's start (and, at
        a plan's end, for its final status, so that the next plan's world has its effects);
        None never waits. `name`: how its feedback names this executor (default: unique per
        instance), so that of two executors that took one plan only the first runs it.
        `report_joints`: whether `succeeded` carries the step's last waypoint's joints."""
        self.report_joints = report_joints
        self.name = name if name is not None else f"executor-{uuid.uuid4().hex[:12]}"
        self.session = session
        self.keys = Keys(robot)
        self.world = SimWorld.from_scene(scene) if scene is not None else None
        self.failures = list(failures)
        self.step_delay = step_delay
        self.republish_scene = republish_scene
        self.confirm_timeout = confirm_timeout
        self.records: list[ExecutionRecord] = []
        self._plans: queue.Queue[dict[str, Any] | None] = queue.Queue()
        self._superseded: set[str] = set()
        self._states: dict[str, set[str]] = {}
        """Every state the daemon published, by plan id."""
        self._claimed_by: dict[str, str | None] = {}
        """The executor each `executing` status named, by plan id."""
        self._failed_messages: dict[str, str | None] = {}
        """The message of each `failed` status the daemon published, by plan id."""
        self._reported_failed: set[str] = set()
        """Plans this executor reported a failed step of (their `failed` status is no cancel)."""
        self._awaiting: str | None = None
        """The plan whose start is being confirmed; rejections naming it are kept."""
        self._refusals: dict[str, str] = {}
        self._lock = threading.Lock()
        self._idle = threading.Condition(self._lock)
        self._news = threading.Condition(self._lock)
        self._pending = 0
        self._received = 0
        self._plan_sub = session.declare_subscriber(self.keys.plans_wildcard, self._on_plan)
        self._status_sub = session.declare_subscriber(self.keys.plan_status_wildcard, self._on_status)
        self._rejected_sub = session.declare_subscriber(self.keys.rejected, self._on_rejected)
        self._worker = threading.Thread(target=self._run, name="clearway-executor", daemon=True)
        self._worker.start()

    def _on_plan(self, sample: zenoh.Sample) -> None:
        try:
            plan = orjson.loads(sample.payload.to_bytes())
        except orjson.JSONDecodeError:
            return
        if not isinstance(plan, dict):
            return
        with self._lock:
            self._pending += 1
        self._plans.put(plan)

    def _on_status(self, sample: zenoh.Sample) -> None:
        try:
            status = orjson.loads(sample.payload.to_bytes())
        except orjson.JSONDecodeError:
            return
        if not isinstance(status, dict) or not isinstance(status.get("state"), str):
            return
        plan_id = str(status.get("plan_id"))
        with self._lock:
            self._states.setdefault(plan_id, set()).add(status["state"])
            if status["state"] == "executing":
                executor = status.get("executor")
                self._claimed_by[plan_id] = executor if isinstance(executor, str) else None
            if status["state"] == "superseded":
                self._superseded.add(plan_id)
            elif status["state"] == "failed":
                message = status.get("message")
                self._failed_messages[plan_id] = message if isinstance(message, str) else None
            self._news.notify_all()

    def _on_rejected(self, sample: zenoh.Sample) -> None:
        """Keeps a rejection of feedback that names the plan being started."""
        try:
            doc = orjson.loads(sample.payload.to_bytes())
        except orjson.JSONDecodeError:
            return
        if not isinstance(doc, dict) or doc.get("key") != self.keys.feedback:
            return
        error = doc.get("error") if isinstance(doc.get("error"), dict) else {}
        message = str(error.get("message", ""))
        code = str(error.get("code", "rejected"))
        # Every executor hears every rejection: the refused feedback's plan and executor, which
        # the rejection names, say whether it is this one's.
        if doc.get("executor") not in (None, self.name):
            return
        with self._lock:
            if self._awaiting is not None and doc.get("plan_id") == self._awaiting:
                self._refusals[self._awaiting] = f"{code}: {message}"
                self._news.notify_all()

    def wait_for(self, count: int, timeout: float = 30.0) -> list[ExecutionRecord]:
        """Waits until `count` plans have been handled and none is pending; returns the records."""
        deadline = time.monotonic() + timeout
        with self._idle:
            while len(self.records) < count or self._pending > 0:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(
                        f"executor handled {len(self.records)} plan(s) of {count} within {timeout:.1f} s"
                    )
                self._idle.wait(left)
            return list(self.records)

    def close(self) -> None:
        """Stops executing and undeclares the subscribers (the session stays open)."""
        self._plan_sub.undeclare()
        self._status_sub.undeclare()
        self._rejected_sub.undeclare()
        self._plans.put(None)
        with self._lock:
            self._news.notify_all()
        self._worker.join(timeout=10.0)

    def __enter__(self) -> "ExecutorSim":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _feedback(self, plan_id: str, step: int, event: str, message: str | None = None,
                  joints: Mapping[str, float] | None = None) -> None:
        # Stamped on the wall clock that perception's scene stamps use, so that a camera
        # frame captured before this event but delivered after it does not undo the step.
        body: dict[str, Any] = {"plan_id": plan_id, "step": step, "event": event, "stamp": time.time(), "executor": self.name}
        if message is not None:
            body["message"] = message
        if joints:
            body["joints"] = dict(joints)
        self.session.put(self.keys.feedback, json.dumps(body), encoding=JSON)

    def _fetch_world(self) -> SimWorld | None:
        """The daemon's world now, or None when no daemon answers."""
        for reply in self.session.get(self.keys.world, timeout=10.0):
            if reply.ok is not None:
                try:
                    return SimWorld.from_world(orjson.loads(reply.ok.payload.to_bytes()))
                except (orjson.JSONDecodeError, KeyError, TypeError, ValueError):
                    return None
        return None

    def _failed_by_daemon(self, plan_id: str) -> bool:
        """Whether the daemon published the plan `failed` without this executor reporting a
        failure (a cancel, or an expiry). The caller holds the lock."""
        return plan_id in self._failed_messages and plan_id not in self._reported_failed

    def _cancelled(self, plan_id: str, steps_done: int) -> ExecutionRecord | None:
        """The `cancelled` record of a plan the daemon failed by itself, else None."""
        with self._lock:
            if not self._failed_by_daemon(plan_id):
                return None
            message = self._failed_messages[plan_id]
        return ExecutionRecord(plan_id, "cancelled", steps_done,
                               message or "the daemon published the plan failed, without a message")

    def _pause(self, plan_id: str, delay: float) -> None:
        """Waits `delay` s in the worker, or less when the daemon fails the plan meanwhile."""
        deadline = time.monotonic() + delay
        with self._news:
            while not self._failed_by_daemon(plan_id):
                left = deadline - time.monotonic()
                if left <= 0:
                    return
                self._news.wait(left)

    def _confirm_start(self, plan_id: str) -> str | None:
        """Waits in the worker (never in a callback) for the daemon's answer to the plan's
        first `started`: None when accepted, else why it is not (`superseded` and `cancelled`,
        a plan the daemon failed by itself, stay apart)."""
        if self.confirm_timeout is None:
            return None
        deadline = time.monotonic() + self.confirm_timeout
        with self._news:
            try:
                while True:
                    if self._failed_by_daemon(plan_id):
                        # Its feedback is refused too, but the status says why.
                        self._refusals.pop(plan_id, None)
                        return "cancelled"
                    if plan_id in self._refusals:
                        return self._refusals.pop(plan_id)
                    states = self._states.get(plan_id, set())
                    claimed = self._claimed_by.get(plan_id)
                    if "executing" in states and claimed not in (None, self.name):
                        # Another executor started it first: the daemon refuses this one's feedback.
                        return f"plan {plan_id} is executed by executor {claimed!r}"
                    if states & {"executing", "done"}:
                        return None
                    if plan_id in self._superseded:
                        return "superseded"
                    left = deadline - time.monotonic()
                    if left <= 0:
                        return f"the daemon did not confirm the start within {self.confirm_timeout:.1f} s"
                    self._news.wait(left)
            finally:
                self._awaiting = None

    def _settle(self, plan_id: str, outcome: str) -> None:
        """Waits (bounded) until the daemon has published the plan's final status, so that the
        next plan's world fetch sees this plan's effects."""
        if self.confirm_timeout is None:
            return
        final = {"done"} if outcome == "done" else {"failed", "superseded"}
        deadline = time.monotonic() + self.confirm_timeout
        with self._news:
            while not (self._states.get(plan_id, set()) & final):
                left = deadline - time.monotonic()
                if left <= 0:
                    return
                self._news.wait(left)

    def _run(self) -> None:
        while True:
            plan = self._plans.get()
            if plan is None:
                return
            record = self._execute(plan)
            with self._idle:
                self.records.append(record)
                self._pending -= 1
                self._idle.notify_all()

    def _execute(self, plan: dict[str, Any]) -> ExecutionRecord:
        plan_id = str(plan.get("plan_id", ""))
        index = self._received
        self._received += 1
        steps = plan.get("steps") or []
        if plan.get("status") != "ok" or not steps:
            return ExecutionRecord(plan_id, "skipped")
        with self._lock:
            if plan_id in self._superseded:
                return ExecutionRecord(plan_id, "superseded", 0)
        # Cancelled (or expired) before it reached this executor: nothing to start.
        cancelled = self._cancelled(plan_id, 0)
        if cancelled is not None:
            return cancelled
        fresh = self._fetch_world()
        if fresh is not None:
            self.world = fresh
        # Only a daemon that answers can accept or refuse the start, and publish statuses.
        confirm = fresh is not None and self.confirm_timeout is not None
        if self.world is None:
            return ExecutionRecord(plan_id, "skipped", message="no world: no daemon answered and no scene was given")
        world = self.world
        failures = list(self.failures)
        for k, step in enumerate(steps):
            with self._lock:
                if plan_id in self._superseded:
                    return ExecutionRecord(plan_id, "superseded", k)
            cancelled = self._cancelled(plan_id, k)
            if cancelled is not None:
                return cancelled
            with self._lock:
                if k == 0 and confirm:
                    self._awaiting = plan_id
            self._feedback(plan_id, k, "started")
            if k == 0 and confirm:
                refusal = self._confirm_start(plan_id)
                if refusal == "superseded":
                    return ExecutionRecord(plan_id, "superseded", 0)
                if refusal == "cancelled":
                    return self._cancelled(plan_id, 0) or ExecutionRecord(plan_id, "cancelled", 0)
                if refusal is not None:
                    return ExecutionRecord(plan_id, "refused", 0, refusal)
            if self.step_delay > 0:
                self._pause(plan_id, self.step_delay)
            # A cancel during the step: the step is not applied, nor reported done.
            cancelled = self._cancelled(plan_id, k)
            if cancelled is not None:
                return cancelled
            failure = next((f for f in failures if f.fails(index, k, len(steps))), None)
            if failure is not None:
                with self._lock:
                    self._reported_failed.add(plan_id)
                self._feedback(plan_id, k, "failed", failure.message)
                if confirm:
                    self._settle(plan_id, "failed")
                return ExecutionRecord(plan_id, "failed", k, failure.message)
            try:
                world.apply(step)
            except (KeyError, ValueError) as err:
                message = str(err.args[0]) if isinstance(err, KeyError) and err.args else str(err)
                with self._lock:
                    self._reported_failed.add(plan_id)
                self._feedback(plan_id, k, "failed", message)
                if confirm:
                    self._settle(plan_id, "failed")
                return ExecutionRecord(plan_id, "failed", k, message)
            if self.republish_scene:
                # As a camera would: perception sees the effect no later than the executor reports it.
                self.session.put(self.keys.scene, json.dumps(world.scene()), encoding=JSON)
            waypoints = step.get("waypoints") or []
            ended_at = waypoints[-1].get("joints") if waypoints and self.report_joints else None
            self._feedback(plan_id, k, "succeeded", joints=ended_at)
        if confirm:
            self._settle(plan_id, "done")
        return ExecutionRecord(plan_id, "done", len(steps))

