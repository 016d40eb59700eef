"""Bad input: each is answered by a clear error, and the daemon keeps serving an unchanged world."""

from __future__ import annotations

import json
from typing import Any, Callable

import pytest
import zenoh
from conftest import JSON, Rejections, load_fixture, publish_and_wait

from clearway import Commander, DaemonError, PerceptionPublisher
from clearway.keys import Keys

KEYS = Keys("justin")


def _cup(object_id: str, x: float, y: float, **changes: Any) -> dict[str, Any]:
    obj = {"id": object_id, "label": "cup", "attributes": {"color": "red"}, "movable": True,
           "position": [x, y, 0.0], "shape": {"type": "cylinder", "radius": 0.03, "height": 0.1}}
    obj.update(changes)
    return obj


def _scene_text(objects: list[dict[str, Any]]) -> str:
    return json.dumps({"objects": objects})


def _many_objects(n: int) -> str:
    objects = [_cup(f"o{i}", 0.3 + 0.0001 * (i % 100), -0.5 + 0.0001 * (i // 100)) for i in range(n)]
    return json.dumps({"objects": objects}, separators=(",", ":"))


BAD_SCENES: dict[str, tuple[str | bytes, set[str]]] = {
    "malformed json": ('{"objects": [', {"malformed_payload"}),
    "not utf-8": (b'\xff\xfe{"objects": []}', {"malformed_payload"}),
    "objects not a list": ('{"objects": {"a": 1}}', {"malformed_payload"}),
    "position of strings": (_scene_text([_cup("a", 0.5, 0.0, position=["x", "y", "z"])]), {"malformed_payload"}),
    "missing shape": ('{"objects": [{"id": "a", "label": "cup", "position": [0.5, 0, 0]}]}', {"malformed_payload"}),
    "unknown shape type": (_scene_text([_cup("a", 0.5, 0.0, shape={"type": "cone", "radius": 0.1})]),
                           {"malformed_payload"}),
    "unknown field": (_scene_text([_cup("a", 0.5, 0.0, colour="red")]), {"malformed_payload"}),
    "NaN": (_scene_text([_cup("a", float("nan"), 0.0)]), {"malformed_payload", "invalid_value"}),
    "infinity": (_scene_text([_cup("a", float("inf"), 0.0)]), {"malformed_payload", "invalid_value"}),
    "overflowing number": ('{"objects": [{"id": "a", "label": "cup", "position": [1e400, 0, 0], '
                           '"shape": {"type": "cylinder", "radius": 0.03, "height": 0.1}}]}',
                           {"malformed_payload", "invalid_value"}),
    "negative radius": (_scene_text([_cup("a", 0.5, 0.0, shape={"type": "cylinder", "radius": -0.03, "height": 0.1})]),
                        {"invalid_value"}),
    "zero height": (_scene_text([_cup("a", 0.5, 0.0, shape={"type": "cylinder", "radius": 0.03, "height": 0.0})]),
                    {"invalid_value"}),
    "negative box size": (_scene_text([_cup("a", 0.5, 0.0, shape={"type": "box", "size": [0.1, -0.1, 0.1]})]),
                          {"invalid_value"}),
    "duplicate ids": (_scene_text([_cup("a", 0.5, 0.0), _cup("a", 0.6, 0.1)]), {"invalid_value"}),
    "10 000 objects": (_many_objects(10_000), {"payload_too_large"}),
    "over the payload limit": (_scene_text([_cup("a", 0.5, 0.0, label="x" * (2 << 20))]), {"payload_too_large"}),
}


@pytest.fixture(scope="module")
def known_world(perception: PerceptionPublisher, commander: Commander) -> dict[str, Any]:
    """paper-exp1 plus two red cups, as the daemon holds it."""
    fixture = load_fixture("paper-exp1")
    scene = dict(fixture["scene"])
    scene["objects"] = scene["objects"] + [_cup("cup_a", 0.8, 0.4), _cup("cup_b", 0.9, 0.5)]
    return publish_and_wait(perception, commander, scene)


def _unchanged(commander: Commander, before: dict[str, Any]) -> None:
    after = commander.world()
    assert after["revision"] == before["revision"], "a refused message changed the world's revision"
    assert after["objects"] == before["objects"]


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
def test_bad_scene_is_rejected(
    case: str, session: zenoh.Session, known_world: dict[str, Any], commander: Commander,
    rejections: Rejections, validate: Callable[[str, Any], None],
) -> None:
    payload, codes = BAD_SCENES[case]
    seen = rejections.count()
    session.put(KEYS.scene, payload, encoding=JSON)
    rejection = rejections.wait_new(seen)
    validate("rejection", rejection)
    assert rejection["key"] == KEYS.scene
    assert rejection["error"]["code"] in codes, rejection
    assert len(rejection["error"]["message"]) > 10
    _unchanged(commander, known_world)


def test_bad_object_updates_are_rejected(
    session: zenoh.Session, known_world: dict[str, Any], commander: Commander, rejections: Rejections,
) -> None:
    cases = [
        (KEYS.object("cup_c"), json.dumps(_cup("cup_c", 0.5, 0.3, shape={"type": "cylinder", "radius": 0.03, "height": -1})),
         {"invalid_value"}),
        (KEYS.object("cup_c"), "{", {"malformed_payload"}),
        (KEYS.object("cup_c"), json.dumps(_cup("cup_d", 0.5, 0.3)), {"invalid_value", "malformed_payload"}),
    ]
    for key, payload, codes in cases:
        seen = rejections.count()
        session.put(key, payload, encoding=JSON)
        rejection = rejections.wait_new(seen)
        assert rejection["key"] == key and rejection["error"]["code"] in codes, (payload[:60], rejection)
        _unchanged(commander, known_world)
    seen = rejections.count()
    session.delete(KEYS.object("no_such_object"))
    rejection = rejections.wait_new(seen)
    assert rejection["error"]["code"] == "unknown_object"
    _unchanged(commander, known_world)


BAD_COMMANDS: dict[str, tuple[Any, str]] = {
    "unknown target": ("grasp the purple elephant", "unknown_target"),
    "unknown target id": ({"task": "grasp", "target": {"id": "nothing_here"}}, "unknown_target"),
    "unknown verb": ("juggle the green bottle", "unknown_verb"),
    "empty text": ("", "empty_command"),
    "blank text": ("   ", "empty_command"),
    "wrong type": ({"task": "grasp", "target": {"id": 5}}, "malformed_payload"),
    "unknown task": ({"task": "throw", "target": {"id": "T"}}, "malformed_payload"),
    "unknown field": ({"text": "grasp the green bottle", "speed": 3}, "malformed_payload"),
    "bad arm": ({"text": "grasp the green bottle", "arms": ["middle"]}, "malformed_payload"),
    "no arms": ({"text": "grasp the green bottle", "arms": []}, "invalid_value"),
}


@pytest.mark.parametrize("case", sorted(BAD_COMMANDS))
def test_bad_command_is_answered_by_an_error(
    case: str, known_world: dict[str, Any], commander: Commander, validate: Callable[[str, Any], None],
) -> None:
    command, code = BAD_COMMANDS[case]
    with pytest.raises(DaemonError) as info:
        if isinstance(command, str):
            commander.command(command, checks="heuristic")
        else:
            commander.query(KEYS.command, json.dumps(command))
    validate("error", {"code": info.value.code, "message": info.value.message})
    assert info.value.code == code, info.value
    assert len(info.value.message) > 10
    _unchanged(commander, known_world)


def test_raw_text_and_raw_bad_payloads_on_command(session: zenoh.Session, known_world: dict[str, Any], commander: Commander) -> None:
    # A payload that is not a JSON object is natural-style text.
    plan = commander.query(KEYS.command, "grasp the green bottle with the right hand",
                           encoding=zenoh.Encoding.TEXT_PLAIN)
    assert plan["target"] == "T" and plan["arms"] == ["right"]
    for payload, code in ((b"\xff\xfe\xfd", "malformed_payload"), ("x" * (2 << 20), "payload_too_large")):
        with pytest.raises(DaemonError) as info:
            commander.query(KEYS.command, payload)
        assert info.value.code == code
    with pytest.raises(DaemonError) as info:
        commander.query(KEYS.explain, "{")
    assert info.value.code == "malformed_payload"
    with pytest.raises(DaemonError) as info:
        commander.explain("no_such_object")
    assert info.value.code == "unknown_object"
    _unchanged(commander, known_world)


def test_ambiguous_target_takes_the_most_accessible_and_names_the_others(
    known_world: dict[str, Any], commander: Commander
) -> None:
    plan = commander.command("grasp the red cup", checks="heuristic")
    assert plan["target"] in ("cup_a", "cup_b")
    assert plan["alternatives"] == [o for o in ("cup_a", "cup_b") if o != plan["target"]]
    _unchanged(commander, known_world)
