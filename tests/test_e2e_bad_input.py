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
    "two objects in one place": (_scene_text([_cup("a", 0.5, 0.0), _cup("b", 0.52, 0.0)]), {"invalid_value"}),
    "10 000 objects": (_many_objects(10_000), {"payload_too_large"}),
    "table 20 km long": (json.dumps({"objects": [], "table": {"x": [-10000, 10000], "y": [-0.8, 0.8], "thickness": 0.05}}),
                         {"invalid_value"}),
    "table to 1e300": (json.dumps({"objects": [], "table": {"x": [0.3, 1e300], "y": [-0.8, 0.8], "thickness": 0.05}}),
                       {"invalid_value"}),
    "table 1e-300 wide": (json.dumps({"objects": [], "table": {"x": [1e-300, 2e-300], "y": [-0.8, 0.8], "thickness": 0.05}}),
                          {"invalid_value"}),
    "object on the base axis": (json.dumps({"objects": [_cup("a", 0.0, 0.0)],
                                            "table": {"x": [-0.2, 1.1], "y": [-0.8, 0.8], "thickness": 0.05}}),
                                {"invalid_value"}),
    "floating object": (_scene_text([_cup("a", 0.5, 0.0, position=[0.5, 0.0, 0.4])]), {"invalid_value"}),
    "object below the table top": (_scene_text([_cup("a", 0.5, 0.0, position=[0.5, 0.0, -1.5])]), {"invalid_value"}),
    "radius 1e-300": (_scene_text([_cup("a", 0.5, 0.0, shape={"type": "cylinder", "radius": 1e-300, "height": 0.1})]),
                      {"invalid_value"}),
    "10 000-character id": (_scene_text([_cup("a" * 10_000, 0.5, 0.0)]), {"invalid_value"}),
    "id with a zero-width space": (_scene_text([_cup("cup\u200b", 0.5, 0.0)]), {"invalid_value"}),
    "id with a newline": (_scene_text([_cup("cup\n1", 0.5, 0.0)]), {"invalid_value"}),
    "over the payload limit": (_scene_text([_cup("a", 0.5, 0.0, label="x" * (2 << 20))]), {"payload_too_large"}),
}


@pytest.fixture(scope="module")
def known_world(perception: PerceptionPublisher, commander: Commander) -> dict[str, Any]:
    """paper-exp1 plus two red cups and a grey post fixed in place, as the daemon holds it."""
    fixture = load_fixture("paper-exp1")
    scene = dict(fixture["scene"])
    post = _cup("post", 1.0, 0.0, label="post", attributes={"color": "grey"}, movable=False)
    scene["objects"] = scene["objects"] + [_cup("cup_a", 0.8, 0.4), _cup("cup_b", 0.9, 0.5), post]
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
        # Into cup_a's place: two solids cannot share it.
        (KEYS.object("cup_c"), json.dumps(_cup("cup_c", 0.81, 0.4)), {"invalid_value"}),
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
    # A key below an object's key is no object's key: refused, not silently missed.
    seen = rejections.count()
    nested = KEYS.object("cup_c") + "/extra"
    session.put(nested, json.dumps(_cup("cup_c", 0.5, 0.3)), encoding=JSON)
    rejection = rejections.wait_new(seen)
    assert rejection["key"] == nested and rejection["error"]["code"] == "invalid_value", rejection
    _unchanged(commander, known_world)
    seen = rejections.count()
    session.delete(KEYS.feedback)
    rejection = rejections.wait_new(seen)
    assert rejection["key"] == KEYS.feedback and "a delete on executor feedback means nothing" in rejection["error"]["message"]
    _unchanged(commander, known_world)


BAD_COMMANDS: dict[str, tuple[Any, str]] = {
    "unknown target": ("grasp the purple elephant", "unknown_target"),
    "unknown target id": ({"task": "grasp", "target": {"id": "nothing_here"}}, "unknown_target"),
    "unknown verb": ("juggle the green bottle", "unknown_verb"),
    "an object without a verb": ("the green bottle, please", "unknown_verb"),
    "a command not to act": ("please don't grasp the green bottle", "invalid_value"),
    "empty text": ("", "empty_command"),
    "blank text": ("   ", "empty_command"),
    "wrong type": ({"task": "grasp", "target": {"id": 5}}, "malformed_payload"),
    "unknown task": ({"task": "throw", "target": {"id": "T"}}, "malformed_payload"),
    "unknown field": ({"text": "grasp the green bottle", "speed": 3}, "malformed_payload"),
    "bad arm": ({"text": "grasp the green bottle", "arms": ["middle"]}, "malformed_payload"),
    "no arms": ({"text": "grasp the green bottle", "arms": []}, "invalid_value"),
    "two objects": ("grasp the red can and the green bottle", "invalid_value"),
    "a choice of two objects": ("grasp the red can or the green bottle", "invalid_value"),
    "a hand the robot lacks": ("grasp the green bottle with the middle hand", "invalid_value"),
    "two hands that disagree": ("grasp the green bottle with the left hand with the right arm", "invalid_value"),
    "no particular object": ("grasp that one", "empty_command"),
    "an action after the grasp": ("grasp the green bottle and put it on the shelf", "unknown_verb"),
    "a quoted id no object has": ('grasp "the"', "unknown_target"),
    "a target fixed in place": ("grasp the grey post", "fixed_target"),
    "a target fixed in place, by id": ({"task": "grasp", "target": {"id": "post"}}, "fixed_target"),
    "a text longer than a command": ("grasp the green bottle" + " with the right hand" * 6000, "payload_too_large"),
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


def test_two_superlatives_before_a_relation_are_read_once(known_world: dict[str, Any], commander: Commander) -> None:
    # "the nearest closest to ..." once turned round for ever in the place words, until the
    # daemon's stack overflowed and the process died. Read once, it is answered: the nearest
    # object closest to the bottle, or an error that says what fits nothing.
    ids = {o["id"] for o in known_world["objects"]}
    for text in ("grasp the nearest closest to the green bottle", "grasp the farthest furthest from the red cup"):
        try:
            assert commander.command(text, checks="heuristic")["target"] in ids
        except DaemonError as error:
            assert error.code == "unknown_target" and "red cup" in error.message, (text, error)
    plan = commander.command("grasp the green bottle", checks="heuristic")
    assert plan["target"] == "T"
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
    # A payload that starts like a JSON object is JSON: broken JSON is not read as a sentence.
    for payload in ('{"text": "grasp the green bottle",}', "{'text': 'grasp T'}", "{grasp T}", '{"task": "grasp", '):
        with pytest.raises(DaemonError) as info:
            commander.query(KEYS.command, payload)
        assert info.value.code == "malformed_payload" and "column" in info.value.message, (payload, info.value)
    # Errors of a command object name what is wrong in it.
    for payload, words in (('{"text": "grasp T", "arms": ["Left"]}', "unknown variant `Left`"),
                           ('{"task": "grasp"}', "missing field `target`"),
                           ('{"target": {"id": "T"}}', '"text" or a "task" field')):
        with pytest.raises(DaemonError) as info:
            commander.query(KEYS.command, payload)
        assert info.value.code == "malformed_payload" and words in info.value.message, (payload, info.value)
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
