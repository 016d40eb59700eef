"""`ExecutorSim`: executes plans step by step against its own copy of the world."""

from __future__ import annotations

import copy
import json
import queue
import threading
import time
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

    def scene(self) -> Scene:
        """The scene perception would see now: the table's objects, sorted by id."""
        doc: Scene = copy.deepcopy(self.extra)
        doc["objects"] = [copy.deepcopy(self.objects[k]) for k in sorted(self.objects)]
        return doc

    def apply(self, step: Mapping[str, Any]) -> None:
        """The effect of a succeeded step: a remove moves the object to `place`, a grasp takes
        the target off the table into the acting hand. Raises `KeyError` for an unknown object."""
        object_id = str(step["object"])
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
    (infeasible or without steps)."""
    steps_done: int = 0


class ExecutorSim:
    """Subscribes to `plans/*` and executes each plan step by step.

    For each step it puts `started` on `executor/feedback`, applies the step to its own world
    (or puts `failed` when a `FailureInjection` says so), republishes its world as the scene
    (a grasped target is no longer on the table), then puts `succeeded`. A failed plan stops; the daemon replans and the new
    plan arrives like any other. Plans are handed from the Zenoh callback to a worker thread
    through a queue, so no callback ever blocks.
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
    ) -> None:
        self.session = session
        self.keys = Keys(robot)
        self.world = SimWorld.from_scene(scene) if scene is not None else None
        self.failures = list(failures)
        self.step_delay = step_delay
        self.republish_scene = republish_scene
        self.records: list[ExecutionRecord] = []
        self._plans: queue.Queue[dict[str, Any] | None] = queue.Queue()
        self._superseded: set[str] = set()
        self._lock = threading.Lock()
        self._idle = threading.Condition(self._lock)
        self._pending = 0
        self._received = 0
        self._plan_sub = session.declare_subscriber(self.keys.plans_wildcard, self._on_plan)
        self._status_sub = session.declare_subscriber(self.keys.plan_status_wildcard, self._on_status)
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
        if isinstance(status, dict) and status.get("state") == "superseded":
            with self._lock:
                self._superseded.add(str(status.get("plan_id")))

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
        self._plans.put(None)
        self._worker.join(timeout=10.0)

    def __enter__(self) -> "ExecutorSim":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _feedback(self, plan_id: str, step: int, event: str, message: str | None = None) -> None:
        body: dict[str, Any] = {"plan_id": plan_id, "step": step, "event": event}
        if message is not None:
            body["message"] = message
        self.session.put(self.keys.feedback, json.dumps(body), encoding=JSON)

    def _fetch_world(self) -> SimWorld | None:
        for reply in self.session.get(self.keys.world, timeout=10.0):
            if reply.ok is not None:
                world = orjson.loads(reply.ok.payload.to_bytes())
                sim = SimWorld.from_scene({"objects": world["objects"]})
                for held in world.get("held", []):
                    sim.held[held["arm"]] = held["object"]
                return sim
        return None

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
        if self.world is None:
            self.world = self._fetch_world()
            if self.world is None:
                return ExecutionRecord(plan_id, "skipped")
        failures = list(self.failures)
        for k, step in enumerate(steps):
            with self._lock:
                if plan_id in self._superseded:
                    return ExecutionRecord(plan_id, "superseded", k)
            self._feedback(plan_id, k, "started")
            if self.step_delay > 0:
                time.sleep(self.step_delay)
            failure = next((f for f in failures if f.fails(index, k, len(steps))), None)
            if failure is not None:
                self._feedback(plan_id, k, "failed", failure.message)
                return ExecutionRecord(plan_id, "failed", k)
            try:
                self.world.apply(step)
            except (KeyError, ValueError) as err:
                self._feedback(plan_id, k, "failed", str(err))
                return ExecutionRecord(plan_id, "failed", k)
            if self.republish_scene:
                # As a camera would: perception sees the effect no later than the executor reports it.
                self.session.put(self.keys.scene, json.dumps(self.world.scene()), encoding=JSON)
            self._feedback(plan_id, k, "succeeded")
        return ExecutionRecord(plan_id, "done", len(steps))
