"""Exceptions the clients raise."""

from __future__ import annotations

from typing import Any


class ClearwayError(Exception):
    """Base of every clearway client error."""


class DaemonError(ClearwayError):
    """The daemon answered with an error body `{code, message}`."""

    def __init__(self, code: str, message: str, key: str = "") -> None:
        self.code = code
        self.message = message
        self.key = key
        super().__init__(f"{code}: {message}" + (f" (on {key})" if key else ""))

    @classmethod
    def from_body(cls, body: bytes | str, key: str = "") -> "DaemonError":
        """Parses an error reply; a body that is not `{code, message}` becomes `internal`."""
        import json

        text = body.decode("utf-8", "replace") if isinstance(body, bytes) else body
        try:
            doc: Any = json.loads(text)
        except ValueError:
            return cls("internal", f"error reply is not JSON: {text[:200]!r}", key)
        if isinstance(doc, dict) and isinstance(doc.get("code"), str):
            return cls(doc["code"], str(doc.get("message", "")), key)
        return cls("internal", f"error reply is not {{code, message}}: {text[:200]!r}", key)


class NoReplyError(ClearwayError):
    """No daemon answered the query: none was reachable on the key, or it did not answer in time."""

    def __init__(self, key: str, timeout: float, *, no_queryable: bool = False) -> None:
        self.key = key
        self.timeout = timeout
        # True: the get ended at once without a reply, so nothing serves `key` (no daemon for
        # this robot, or none reachable). False: the timeout expired.
        self.no_queryable = no_queryable
        if no_queryable:
            message = (f"no daemon (queryable) answered on {key}: "
                       "is clearwayd running for this robot and reachable?")
        else:
            message = f"no reply on {key} within {timeout:.1f} s: is clearwayd running for this robot?"
        super().__init__(message)
