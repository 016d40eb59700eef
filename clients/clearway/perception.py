"""`PerceptionPublisher`: what a perception node does, for tests and demos."""

from __future__ import annotations

import copy
import json
import threading
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import zenoh

from clearway.keys import Keys
from clearway.scene import Scene, load_scene

JSON = zenoh.Encoding.APPLICATION_JSON


class PerceptionPublisher:
    """Publishes scenes and per-object updates for one robot, and remembers the latest scene.

    It declares a queryable on the scene key and answers every get with its latest scene
    (upserts and deletes applied), so that a daemon that restarts can refill its world.
    Queries are answered on a worker thread, never inside a Zenoh callback.
    """

    def __init__(self, session: zenoh.Session, robot: str = "justin") -> None:
        self.session = session
        self.keys = Keys(robot)
        self._lock = threading.Lock()
        self._latest: Scene | None = None
        self._queryable = session.declare_queryable(self.keys.scene)
        self._worker = threading.Thread(target=self._serve, name="clearway-perception", daemon=True)
        self._worker.start()

    @property
    def latest_scene(self) -> Scene | None:
        """A copy of the scene a get would be answered with (None before the first publish)."""
        with self._lock:
            return copy.deepcopy(self._latest)

    def publish_scene(self, scene: str | Path | Mapping[str, Any]) -> Scene:
        """Puts a full scene (a file, a fixture file, or a dict) and returns it."""
        doc = load_scene(scene)
        with self._lock:
            self._latest = copy.deepcopy(doc)
        self.session.put(self.keys.scene, json.dumps(doc), encoding=JSON)
        return doc

    def publish_raw(self, payload: bytes | str) -> None:
        """Puts `payload` on the scene key as it is: for testing how the daemon refuses bad input."""
        self.session.put(self.keys.scene, payload, encoding=JSON)

    def upsert(self, obj: Mapping[str, Any]) -> None:
        """Puts one object on `perception/objects/{id}` (added, or replacing the one with its id).

        A `stamp` in `obj` (when it was seen, seconds, the scenes' clock) lets the daemon refuse
        an update that arrives out of order or was captured before an executed step moved the
        object."""
        doc = copy.deepcopy(dict(obj))
        object_id = str(doc["id"])
        with self._lock:
            if self._latest is not None:
                objects = [o for o in self._latest["objects"] if o.get("id") != object_id]
                objects.append(copy.deepcopy(doc))
                self._latest["objects"] = objects
        self.session.put(self.keys.object(object_id), json.dumps(doc), encoding=JSON)

    def delete(self, object_id: str) -> None:
        """Deletes one object with a Zenoh delete on `perception/objects/{id}`."""
        with self._lock:
            if self._latest is not None:
                self._latest["objects"] = [o for o in self._latest["objects"] if o.get("id") != object_id]
        self.session.delete(self.keys.object(object_id))

    def close(self) -> None:
        """Stops answering gets (the session stays open; its owner closes it)."""
        self._queryable.undeclare()
        self._worker.join(timeout=5.0)

    def __enter__(self) -> "PerceptionPublisher":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _serve(self) -> None:
        for query in self._queryable:
            try:
                with self._lock:
                    latest = None if self._latest is None else json.dumps(self._latest)
                if latest is not None:
                    query.reply(self.keys.scene, latest, encoding=JSON)
            finally:
                query.drop()
