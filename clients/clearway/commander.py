"""`Commander`: sends commands to the daemon and asks it about its world."""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from typing import Any

import orjson
import zenoh

from clearway.errors import DaemonError, NoReplyError
from clearway.keys import Keys

JSON = zenoh.Encoding.APPLICATION_JSON

# A get that ends without a reply sooner than this fraction of its timeout found nothing to ask.
_NO_QUERYABLE_FRACTION = 0.5
# The entity id of a Zenoh node's routing core, never given to a queryable.
_ROUTING_CORE_ENTITY = 0


def _is_zenoh_timeout(reply: zenoh.Reply) -> bool:
    """Whether `reply` is the error Zenoh itself delivers when a get's timeout expires.

    Zenoh 1.x sends the text `Timeout` from one of two places, whichever is first: the
    asking session (no replier, encoding zenoh/string) or the routing core of a node on the
    way to the queryable (a replier with entity id 0, which Zenoh reserves for it). Replies
    of a queryable, such as the daemon's JSON errors, always carry an entity id above 0.
    """
    err = reply.err
    if err is None or err.payload.to_bytes() != b"Timeout":
        return False
    replier = getattr(reply, "replier_id", None)
    return replier is None or int(replier.eid) == _ROUTING_CORE_ENTITY


class Commander:
    """Commands the daemon of one robot over a Zenoh session it does not own.

    Every call is a Zenoh get that waits for the daemon's single reply: the plan (or world,
    or explain reply) as a dict, or a `DaemonError` carrying the daemon's `{code, message}`.
    """

    def __init__(self, session: zenoh.Session, robot: str = "justin", timeout: float = 30.0) -> None:
        self.session = session
        self.keys = Keys(robot)
        self.timeout = timeout

    def command(
        self,
        command: str | Mapping[str, Any],
        *,
        arms: Sequence[str] | None = None,
        checks: str | None = None,
        timeout: float | None = None,
    ) -> dict[str, Any]:
        """Sends a command and returns the plan.

        `command` is natural-style text ("grasp the green bottle") or a structured command
        (`{"task": "grasp", "target": {...}}`); `arms` and `checks` override what it says.
        An infeasible plan is returned, not raised: it is an answer, with its `reason`.
        """
        if isinstance(command, str):
            body: dict[str, Any] = {"text": command}
        else:
            body = dict(command)
        if arms is not None:
            body["arms"] = list(arms)
        if checks is not None:
            body["checks"] = checks
        return self.query(self.keys.command, json.dumps(body), timeout=timeout)

    def world(self, timeout: float | None = None) -> dict[str, Any]:
        """The daemon's world model with its revision."""
        return self.query(self.keys.world, None, timeout=timeout)

    def explain(
        self,
        object_id: str,
        *,
        arms: Sequence[str] | None = None,
        checks: str | None = None,
        timeout: float | None = None,
    ) -> dict[str, Any]:
        """Histograms, reachability and removal tree of one object, without planning."""
        body: dict[str, Any] = {"object": object_id}
        if arms is not None:
            body["arms"] = list(arms)
        if checks is not None:
            body["checks"] = checks
        return self.query(self.keys.explain, json.dumps(body), timeout=timeout)

    def cancel(self, plan_id: str, reason: str | None = None, *, timeout: float | None = None) -> dict[str, Any]:
        """Cancels plan `plan_id`: a waiting plan is withdrawn, an executing one is stopped.

        Returns the plan's new status (state `failed`, its message saying it was cancelled,
        with `reason` when given). A plan the daemon does not know, or one that is finished
        already, is a `DaemonError` (`invalid_value`); no reply is a `NoReplyError`, as for
        every other call. A bad `plan_id` (not one key chunk) is a `ValueError`.
        """
        key = self.keys.plan_cancel(plan_id)
        payload = None if reason is None else json.dumps({"reason": reason})
        return self.query(key, payload, timeout=timeout)

    def query(
        self,
        key: str,
        payload: str | bytes | None,
        *,
        timeout: float | None = None,
        encoding: zenoh.Encoding = JSON,
    ) -> dict[str, Any]:
        """One get on `key` (payload sent with `encoding`): the first reply's JSON body, or
        the error it carries.

        Raises `NoReplyError` when no daemon answers: at once when nothing serves `key`
        (`no_queryable`), or when the timeout expires.
        """
        wait = self.timeout if timeout is None else timeout
        kwargs: dict[str, Any] = {"timeout": wait}
        if payload is not None:
            kwargs["payload"] = payload
            kwargs["encoding"] = encoding
        started = time.monotonic()
        for reply in self.session.get(key, **kwargs):
            if reply.ok is not None:
                # orjson: a plan is some 50 kB of JSON, and the standard parser took about
                # half of this client's CPU time per command (0.6 ms of 1.2); orjson takes
                # 0.13 ms and gives the same values (both parse numbers correctly rounded).
                try:
                    return orjson.loads(reply.ok.payload.to_bytes())
                except orjson.JSONDecodeError as err:
                    raise DaemonError("internal", f"reply on {key} is not JSON: {err}", key) from err
            if _is_zenoh_timeout(reply):
                raise NoReplyError(key, wait)
            raise DaemonError.from_body(reply.err.payload.to_bytes(), key)
        elapsed = time.monotonic() - started
        raise NoReplyError(key, wait, no_queryable=elapsed < _NO_QUERYABLE_FRACTION * wait)

    def is_alive(self, timeout: float = 1.0) -> bool:
        """Whether the daemon's liveliness token is visible."""
        replies = self.session.liveliness().get(self.keys.alive, timeout=timeout)
        return any(reply.ok is not None for reply in replies)

    def wait_alive(self, timeout: float = 30.0) -> None:
        """Waits until the daemon's liveliness token appears, or raises `NoReplyError`."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.is_alive(timeout=min(1.0, max(0.1, deadline - time.monotonic()))):
                return
            time.sleep(0.05)
        raise NoReplyError(self.keys.alive, timeout)
