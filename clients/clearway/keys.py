"""The key-expression table of one robot, mirroring `proto/src/keys.rs`."""

from __future__ import annotations

from dataclasses import dataclass

ROOT = "clearway"
_RESERVED = ("/", "*", "$", "?", "#")


def _check_chunk(s: str, what: str) -> str:
    """`s` if usable as one chunk of our keys: no separator or wildcard, and not a Zenoh
    verbatim chunk (`@...`), which wildcard subscriptions do not match."""
    if not s or any(c in s for c in _RESERVED) or s.startswith("@"):
        raise ValueError(
            f"{what} {s!r} is not usable in a key expression "
            "(it must be non-empty, free of '/', '*', '$', '?', '#', and not start with '@')"
        )
    return s


@dataclass(frozen=True)
class Keys:
    """Every key of robot `robot` (`clearway/{robot}/...`)."""

    robot: str = "justin"

    def __post_init__(self) -> None:
        _check_chunk(self.robot, "robot name")
        if any(c.isspace() or not c.isprintable() for c in self.robot):
            raise ValueError(f"robot name {self.robot!r} is not usable in a key expression (it has white space)")

    def _key(self, rest: str) -> str:
        return f"{ROOT}/{self.robot}/{rest}"

    @property
    def scene(self) -> str:
        """Full scenes (perception puts, and answers gets with its latest)."""
        return self._key("perception/scene")

    def object(self, object_id: str) -> str:
        """One object's upsert or delete."""
        return self._key(f"perception/objects/{_check_chunk(object_id, 'object id')}")

    @property
    def command(self) -> str:
        """Commands: a get is answered with the plan or an error."""
        return self._key("command")

    def plan(self, plan_id: str) -> str:
        """One published plan."""
        return self._key(f"plans/{_check_chunk(plan_id, 'plan id')}")

    @property
    def plans_wildcard(self) -> str:
        """Every plan (not their statuses: `*` matches one chunk)."""
        return self._key("plans/*")

    def plan_status(self, plan_id: str) -> str:
        """One plan's status changes."""
        return f"{self.plan(plan_id)}/status"

    @property
    def plan_status_wildcard(self) -> str:
        """Every plan's status changes."""
        return self._key("plans/*/status")

    def plan_cancel(self, plan_id: str) -> str:
        """One plan's cancel: a get is answered with the plan's new status or an error, a put's
        refusal goes to `rejected`."""
        return f"{self.plan(plan_id)}/cancel"

    @property
    def plan_cancel_wildcard(self) -> str:
        """Every plan's cancel key (what the daemon serves; a cancel itself names one plan)."""
        return self._key("plans/*/cancel")

    @property
    def feedback(self) -> str:
        """Executor feedback."""
        return self._key("executor/feedback")

    @property
    def world(self) -> str:
        """The daemon's world model (get)."""
        return self._key("world")

    @property
    def explain(self) -> str:
        """Histograms and removal tree for an object (get)."""
        return self._key("explain")

    @property
    def alive(self) -> str:
        """The daemon's liveliness token."""
        return self._key("alive")

    @property
    def rejected(self) -> str:
        """Where the daemon reports every put it refused."""
        return self._key("rejected")

    def plan_id_of(self, key: str) -> str | None:
        """The plan id of a `plans/{id}` key, or None when `key` is not one (a plan's
        `status` or `cancel` key is not)."""
        prefix = self._key("plans/")
        if not key.startswith(prefix):
            return None
        rest = key[len(prefix):]
        return rest if rest and "/" not in rest else None
