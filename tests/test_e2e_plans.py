"""Every fixture scene through the real daemon: published, commanded by its text, plan checked."""

from __future__ import annotations

import copy
import math
from typing import Any, Callable

import pytest
from conftest import (
    FIXTURE_NAMES,
    check_plan_structure,
    load_fixture,
    publish_and_wait,
    approx_abs,
    request_arms,
)

from clearway import Commander, DaemonError, PerceptionPublisher
from clearway.accessibility import histogram


def _reference_histograms(scene: dict[str, Any], target: str, steps: list[dict[str, Any]]) -> dict[tuple[str, ...], dict[str, list[float]]]:
    """The Python reference histograms of the target at the root and after each removal."""
    objects = copy.deepcopy(scene["objects"])
    out = {}
    removed: list[str] = []
    for step in [None, *steps]:
        if step is not None:
            for o in objects:
                if o["id"] == step["object"]:
                    o["position"] = [step["place"][0], step["place"][1], o["position"][2]]
            removed.append(step["object"])
        t = next(o for o in objects if o["id"] == target)
        others = [o for o in objects if o["id"] != target]
        out[tuple(removed)] = {arm: histogram(t, others, arm) for arm in ("right", "left")}
    return out


@pytest.mark.parametrize("name", FIXTURE_NAMES)
def test_heuristic_plan_is_exactly_the_expected_one(
    name: str, perception: PerceptionPublisher, commander: Commander, validate: Callable[[str, Any], None]
) -> None:
    fixture = load_fixture(name)
    world = publish_and_wait(perception, commander, fixture)
    validate("world", world)
    plan = commander.command(fixture["request"]["command"], arms=request_arms(fixture), checks="heuristic")
    validate("plan", plan)
    expect = fixture["expect_heuristic"]
    assert plan["target"] == fixture["request"]["target"]
    assert plan["checks"] == "heuristic"
    assert sorted(plan["arms"]) == sorted(fixture["request"]["arms"])
    assert plan["world_revision"] == world["revision"]
    assert plan["status"] == expect["status"], plan.get("reason")
    if expect["status"] == "infeasible":
        assert plan["steps"] == []
        assert plan["reason"]["code"] == "unmovable_blocker", plan["reason"]
        assert plan["reason"]["message"]
        return
    removals = plan["steps"][:-1]
    assert [(s["action"], s["object"], s["arm"], s["sector"]) for s in removals] == [
        ("remove", r["id"], r["arm"], r["sector"]) for r in expect["removals"]]
    for step, want in zip(removals, expect["removals"]):
        assert step["place"] == [approx_abs(want["place"][0]), approx_abs(want["place"][1])]
    grasp = plan["steps"][-1]
    assert (grasp["action"], grasp["object"], grasp["arm"], grasp["sector"]) == (
        "grasp", plan["target"], expect["target"]["arm"], expect["target"]["sector"])
    assert grasp["p"] == approx_abs(expect["target"]["p"])
    # The diagnostics carry the target's histograms at the root and after each removal.
    reference = _reference_histograms(fixture["scene"], plan["target"], removals)
    seen = set()
    for h in plan["diagnostics"]["histograms"]:
        assert h["object"] == plan["target"]
        key = tuple(h["removed"])
        assert key in reference, f"histogram after removing {key} is not a state of the plan"
        want = reference[key][h["arm"]]
        assert len(h["p"]) == len(want) == len(h["phi"]) == len(h["open"])
        for i, (got, ref) in enumerate(zip(h["p"], want)):
            assert got == approx_abs(ref), f"{h['arm']} after {key}, sector {i}"
        assert h["open"] == [v < h["threshold"] for v in h["p"]]
        seen.add((key, h["arm"]))
    assert {((), arm) for arm in plan["arms"]} <= seen
    root = {h["arm"]: h["p"] for h in plan["diagnostics"]["histograms"] if not h["removed"]}
    for arm, values in root.items():
        for got, ref in zip(values, fixture["reference_histograms_at_root"][arm]):
            assert got == approx_abs(ref)
    tree = plan["diagnostics"]["tree"]
    assert tree["chosen_leaf"] in tree["leaves"]


@pytest.mark.parametrize("name", FIXTURE_NAMES)
def test_full_plan_is_structurally_valid(
    name: str, perception: PerceptionPublisher, commander: Commander, validate: Callable[[str, Any], None]
) -> None:
    fixture = load_fixture(name)
    publish_and_wait(perception, commander, fixture)
    plan = commander.command(fixture["request"]["command"], arms=request_arms(fixture), timeout=300)
    validate("plan", plan)
    assert plan["checks"] == "full"
    assert plan["target"] == fixture["request"]["target"]
    if plan["status"] == "infeasible":
        assert name == "walled", f"{name}: {plan.get('reason')}"
        assert plan["steps"] == [] and plan["reason"]["message"]
        return
    assert name != "walled", "the walled target cannot be reached"
    check_plan_structure(plan, fixture["scene"], fixture["request"]["target"])


def test_structured_command_and_explain(
    perception: PerceptionPublisher, commander: Commander, validate: Callable[[str, Any], None]
) -> None:
    fixture = load_fixture("paper-exp1")
    world = publish_and_wait(perception, commander, fixture)
    plan = commander.command({"task": "grasp", "target": {"label": "bottle", "attributes": {"color": "green"}},
                              "arms": ["right"], "checks": "heuristic"})
    validate("plan", plan)
    assert plan["target"] == "T"
    assert [s["object"] for s in plan["steps"]] == ["1", "2", "T"]
    explain = commander.explain("T", arms=["right"], checks="heuristic")
    validate("explain_reply", explain)
    assert explain["object"] == "T" and explain["world_revision"] == world["revision"]
    right_root = next(h for h in explain["histograms"] if h["arm"] == "right" and not h["removed"])
    for got, ref in zip(right_root["p"], fixture["reference_histograms_at_root"]["right"]):
        assert got == approx_abs(ref)
    tree = explain["tree"]
    assert tree["chosen_leaf"] in tree["leaves"]
    assert commander.world()["revision"] == world["revision"], "explain and commands do not change the world"


def test_a_place_in_the_words_picks_the_object(perception: PerceptionPublisher, commander: Commander) -> None:
    """"The cup on the left", "the nearest jar", "the jar next to the green bottle", "the
    largest jar" on clutter-20: the object the daemon takes is the one the scene's positions
    (x forward, y to the robot's left) or shapes give, and objects within 2 cm (5 % for a
    size) of it are named as alternatives."""
    fixture = load_fixture("clutter-20")
    publish_and_wait(perception, commander, fixture)
    objects = fixture["scene"]["objects"]

    def labelled(label: str, color: str | None = None) -> list[dict[str, Any]]:
        return [o for o in objects if o["label"] == label and (color is None or o["attributes"].get("color") == color)]

    def best(candidates: list[dict[str, Any]], measure: Callable[[dict[str, Any]], float]) -> set[str]:
        top = max(measure(o) for o in candidates)
        return {o["id"] for o in candidates if measure(o) >= top - 0.02}

    bottle = labelled("bottle", "green")[0]
    gap = lambda o: -math.dist(o["position"][:2], bottle["position"][:2])  # noqa: E731
    cases = {
        "grasp the cup on the left": best(labelled("cup"), lambda o: o["position"][1]),
        "pick up the rightmost cup with the right hand": best(labelled("cup"), lambda o: -o["position"][1]),
        "take the nearest jar": best(labelled("jar"), lambda o: -math.hypot(*o["position"][:2])),
        "fetch the black jar next to the green bottle": best(labelled("jar", "black"), gap),
        "grasp the glass at the back": best(labelled("glass"), lambda o: o["position"][0]),
        "grasp the glass farthest from the green bottle": best(labelled("glass"), lambda o: -gap(o)),
    }
    jars = labelled("jar")
    middle = [sum(o["position"][i] for o in jars) / len(jars) for i in (0, 1)]

    def off_the_line(o: dict[str, Any], a: dict[str, Any], b: dict[str, Any]) -> float:
        """How far o stands from the line from a to b; infinite outside the square whose
        diagonal joins them."""
        (px, py), (ax, ay), (bx, by) = o["position"][:2], a["position"][:2], b["position"][:2]
        length = math.hypot(bx - ax, by - ay)
        t = ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / length
        off = math.hypot(px - ax - (bx - ax) * t / length, py - ay - (by - ay) * t / length)
        return off if off < min(t, length - t) else math.inf

    [white_jar], [red_mug] = labelled("jar", "white"), labelled("mug", "red")
    cases["grasp the jar between the white jar and the red mug"] = best(
        [o for o in jars if o is not white_jar and off_the_line(o, white_jar, red_mug) < math.inf],
        lambda o: -off_the_line(o, white_jar, red_mug))
    cases["grasp the middle jar"] = best(jars, lambda o: -math.dist(o["position"][:2], middle))
    # The middle of the table is the table top's, not that of where the jars stand.
    table = commander.world()["table"]
    table_middle = [0.5 * sum(table["x"]), 0.5 * sum(table["y"])]
    cases["grasp the jar in the middle of the table"] = best(jars, lambda o: -math.dist(o["position"][:2], table_middle))
    assert cases["grasp the jar in the middle of the table"] != cases["grasp the middle jar"], "the two middles differ here"
    def volume(o: dict[str, Any]) -> float:
        shape = o["shape"]
        if shape["type"] == "cylinder":
            return math.pi * shape["radius"] ** 2 * shape["height"]
        return shape["size"][0] * shape["size"][1] * shape["size"][2]

    def height(o: dict[str, Any]) -> float:
        return o["shape"]["height"] if o["shape"]["type"] == "cylinder" else o["shape"]["size"][2]

    def best_size(candidates: list[dict[str, Any]], measure: Callable[[dict[str, Any]], float]) -> set[str]:
        top = max(measure(o) for o in candidates)
        return {o["id"] for o in candidates if measure(o) >= top - 0.05 * abs(top)}

    cases["grasp the largest jar"] = best_size(labelled("jar"), volume)
    cases["grasp the shortest glass"] = best_size(labelled("glass"), lambda o: -height(o))
    by_y = sorted(labelled("cup"), key=lambda o: (-o["position"][1], o["id"]))
    second_y = by_y[1]["position"][1]
    cases["grasp the second cup from the left"] = {o["id"] for o in by_y[1:] if o["position"][1] >= second_y - 0.02}
    [left_jar] = best(labelled("jar"), lambda o: o["position"][1])
    jar = next(o for o in objects if o["id"] == left_jar)
    cases["grasp the cup next to the jar on the left"] = best(labelled("cup"), lambda o: -math.dist(o["position"][:2], jar["position"][:2]))
    # A size and a place together: the first picks the half it points to (the better half of
    # the measure, and at least the extreme's ties), the last picks in it.
    def half(candidates: list[dict[str, Any]], measure: Callable[[dict[str, Any]], float], size: bool) -> list[dict[str, Any]]:
        top, least = max(map(measure, candidates)), min(map(measure, candidates))
        tied = top - 0.05 * abs(top) if size else top - 0.02
        return [o for o in candidates if measure(o) >= min(0.5 * (top + least), tied)]

    cases["grasp the tallest cup on the right"] = best_size(half(labelled("cup"), lambda o: -o["position"][1], False), height)
    cases["grasp the big jar on the left"] = best(half(labelled("jar"), volume, True), lambda o: o["position"][1])
    left_jars = sorted(half(labelled("jar"), lambda o: o["position"][1], False), key=lambda o: (-volume(o), o["id"]))
    cases["grasp the second largest jar on the left"] = {
        o["id"] for o in left_jars[1:] if volume(o) >= volume(left_jars[1]) - 0.05 * volume(left_jars[1])}
    # Two adjectives before the noun: the one farther from the noun picks last, unless only
    # the nearer one is a superlative.
    cases["grasp the big left jar"] = best_size(half(labelled("jar"), lambda o: o["position"][1], False), volume)
    cases["grasp the left big jar"] = best(half(labelled("jar"), volume, True), lambda o: o["position"][1])
    cases["grasp the smallest back mug"] = best_size(half(labelled("mug"), lambda o: o["position"][0], False), lambda o: -volume(o))
    cases["grasp the back small mug"] = best(half(labelled("mug"), lambda o: -volume(o), True), lambda o: o["position"][0])
    assert cases["grasp the smallest back mug"] != cases["grasp the back small mug"], "the order of the adjectives matters here"
    # Two relations joined by "and": of the objects in both quarters, the nearest to the two
    # others (the least sum of the distances), said in either order.
    def quarter(relation: str, o: dict[str, Any], other: dict[str, Any]) -> bool:
        dx, dy = o["position"][0] - other["position"][0], o["position"][1] - other["position"][1]
        return {"in front of": -dx > abs(dy), "left of": dy > abs(dx), "behind": dx > abs(dy)}[relation]

    def in_both(candidates: list[dict[str, Any]], first: tuple[str, dict[str, Any]], second: tuple[str, dict[str, Any]]) -> set[str]:
        both = [o for o in candidates if quarter(first[0], o, first[1]) and quarter(second[0], o, second[1])]
        return best(both, lambda o: -math.dist(o["position"][:2], first[1]["position"][:2]) - math.dist(o["position"][:2], second[1]["position"][:2]))

    [white_box], [blue_mug] = labelled("box", "white"), labelled("mug", "blue")
    others = [o for o in labelled("mug") if o is not blue_mug]
    joined = in_both(others, ("in front of", white_box), ("left of", blue_mug))
    cases["grasp the mug in front of the white box and left of the blue mug"] = joined
    cases["grasp the mug to the left of the blue mug and in front of the white box"] = joined
    def alone(relation: str, other: dict[str, Any]) -> set[str]:
        return best([o for o in others if quarter(relation, o, other)], lambda o: -math.dist(o["position"][:2], other["position"][:2]))

    assert joined not in (alone("in front of", white_box), alone("left of", blue_mug)), "each place alone picks otherwise here"
    # A relative clause says the same, and an address before the command is dropped.
    cases["Justin, grasp the cup that is on the left"] = cases["grasp the cup on the left"]
    cases["fetch the jar that is black next to the green bottle"] = cases["fetch the black jar next to the green bottle"]
    for text, meant in cases.items():
        plan = commander.command(text, checks="heuristic")
        assert plan["target"] in meant, (text, plan["target"], meant)
        assert set(plan.get("alternatives", [])) == meant - {plan["target"]}, (text, plan.get("alternatives"))
    assert commander.command("grasp the cup on the left")["target"] in cases["grasp the cup on the left"]
    # The structured form of the same places.
    structured = {
        "grasp the cup on the left": {"label": "cup", "place": {"extreme": "left"}},
        "grasp the second cup from the left": {"label": "cup", "place": {"extreme": "left", "rank": 2}},
        "fetch the black jar next to the green bottle": {
            "label": "jar", "attributes": {"color": "black"},
            "place": {"relation": "next_to", "of": {"label": "bottle", "attributes": {"color": "green"}}}},
        "grasp the largest jar": {"label": "jar", "place": {"extreme": "largest"}},
        "grasp the middle jar": {"label": "jar", "place": {"extreme": "middle"}},
        "grasp the jar in the middle of the table": {"label": "jar", "place": {"extreme": "table_middle"}},
        "grasp the jar between the white jar and the red mug": {"label": "jar", "place": {
            "relation": "between", "of": {"label": "jar", "attributes": {"color": "white"}},
            "and": {"label": "mug", "attributes": {"color": "red"}}}},
        "grasp the glass farthest from the green bottle": {
            "label": "glass", "place": {"relation": "far_from", "of": {"label": "bottle", "attributes": {"color": "green"}}}},
        "grasp the tallest cup on the right": {"label": "cup", "place": {"extreme": "tallest", "within": {"extreme": "right"}}},
        "grasp the second largest jar on the left": {"label": "jar", "place": {"extreme": "largest", "rank": 2, "within": {"extreme": "left"}}},
        "grasp the mug in front of the white box and left of the blue mug": {"label": "mug", "place": {
            "relation": "in_front_of", "of": {"label": "box", "attributes": {"color": "white"}},
            "also": {"relation": "left_of", "of": {"label": "mug", "attributes": {"color": "blue"}}}}},
    }
    for text, target in structured.items():
        plan = commander.command({"task": "grasp", "target": target}, checks="heuristic")
        assert plan["target"] in cases[text], (target, plan["target"])
    with pytest.raises(DaemonError) as info:
        commander.command({"task": "grasp", "target": {"label": "cup", "place": {"relation": "behind"}}})
    assert info.value.code == "invalid_value" and '"of"' in info.value.message, info.value
    mugs = {o["id"] for o in labelled("mug")}
    assert all(o["position"][0] < labelled("box", "white")[0]["position"][0] for o in labelled("mug"))
    with pytest.raises(DaemonError) as info:
        commander.command("grasp the mug behind the white box")
    assert info.value.code == "unknown_target"
    assert "stands behind" in info.value.message and all(m in info.value.message for m in mugs), info.value.message


def test_the_ways_people_say_a_grasp_name_the_same_object(perception: PerceptionPublisher, commander: Commander) -> None:
    """Wishes, request frames, thanks, manner, "use the left hand to", an id said aloud and partitives, sent
    over Zenoh as plain text: each names the object and the hand that the plain command does."""
    fixture = load_fixture("clutter-20")
    publish_and_wait(perception, commander, fixture)
    objects = fixture["scene"]["objects"]
    mugs = [o for o in objects if o["label"] == "mug"]
    volume = lambda o: math.pi * o["shape"]["radius"] ** 2 * o["shape"]["height"]  # noqa: E731
    biggest_mug = max(mugs, key=volume)["id"]
    cases = {
        "I want the green bottle": ("bottle_1", None),
        "I'd like you to pick up the green bottle with the left hand, thank you": ("bottle_1", "left"),
        "use the left hand to grasp the green bottle": ("bottle_1", "left"),
        "carefully pick up bottle 1 from the table, thanks": ("bottle_1", None),
        "hold the biggest of the mugs": (biggest_mug, None),
        "would you mind grabbing the green bottle with the left hand": ("bottle_1", "left"),
        "can I have the green bottle": ("bottle_1", None),
        "go and get the green bottle": ("bottle_1", None),
        "give the green bottle to me with the right hand": ("bottle_1", "right"),
        "grasp that green bottle over there": ("bottle_1", None),
    }
    for text, (target, arm) in cases.items():
        plan = commander.command(text, checks="heuristic")
        assert plan["target"] == target, (text, plan["target"])
        if arm is not None:
            assert plan["arms"] == [arm] and all(step["arm"] == arm for step in plan["steps"]), (text, plan["arms"])
    # A partitive over several objects is as ambiguous as their plural: the same pick, and the
    # others named.
    plural = commander.command("grasp the cups", checks="heuristic")
    one_of = commander.command("grasp one of the cups", checks="heuristic")
    cups = {o["id"] for o in objects if o["label"] == "cup"}
    assert one_of["target"] == plural["target"] and {one_of["target"], *one_of["alternatives"]} == cups
    # A correction keeps the object said last; the objects not meant are left out.
    [red_mug] = [o["id"] for o in objects if o["label"] == "mug" and o["attributes"]["color"] == "red"]
    assert commander.command("grasp the green bottle, I mean the red mug", checks="heuristic")["target"] == red_mug
    not_orange = {o["id"] for o in objects if o["label"] == "cup" and o["attributes"]["color"] != "orange"}
    assert not_orange and not_orange != cups
    for text in ("grasp a cup that is not orange", "grasp any cup except the orange ones", "grasp the non-orange cup"):
        plan = commander.command(text, checks="heuristic")
        assert {plan["target"], *plan["alternatives"]} == not_orange, (text, plan["target"], plan["alternatives"])
    # So is a cup said by how easy it is to take, or at random: the most accessible, the same one.
    for text in ("grasp the easiest cup to reach", "grasp a random cup", "grasp whichever cup is easiest"):
        easy = commander.command(text, checks="heuristic")
        assert (easy["target"], set(easy["alternatives"])) == (plural["target"], set(plural["alternatives"])), text


def test_a_kind_of_object_names_every_object_of_it(perception: PerceptionPublisher, commander: Commander) -> None:
    """"Bring me a drink", "something to drink from", "a container" over Zenoh: the target and
    the alternatives are exactly the objects whose labels are of that kind, and a kind with
    nothing of it on the table is an error that says what it covers."""
    fixture = load_fixture("clutter-20")
    publish_and_wait(perception, commander, fixture)
    objects = fixture["scene"]["objects"]
    of_labels = lambda *labels: {o["id"] for o in objects if o["label"] in labels}  # noqa: E731
    cases = {
        "bring me a drink": of_labels("bottle", "can", "cup", "glass", "mug"),
        "get me something to drink from": of_labels("cup", "glass", "mug"),
        "grasp a container": of_labels("bottle", "can", "cup", "glass", "mug", "jar", "box"),
        "grasp the black drinkware": {o["id"] for o in objects if o["label"] in ("cup", "glass", "mug") and o["attributes"]["color"] == "black"},
    }
    for text, ids in cases.items():
        plan = commander.command(text, checks="heuristic")
        assert {plan["target"], *plan["alternatives"]} == ids, text
    # The structured form says the same with "kind" and "except".
    structured = {"task": "grasp", "target": {"kind": "drinkware", "except": [{"attributes": {"color": "black"}}]}}
    plan = commander.command(structured, checks="heuristic")
    assert {plan["target"], *plan["alternatives"]} == cases["get me something to drink from"] - cases["grasp the black drinkware"]
    # The plural of the kind picks the same object as the kind.
    assert commander.command("grasp one of the drinks", checks="heuristic")["target"] == commander.command("bring me a drink", checks="heuristic")["target"]
    with pytest.raises(DaemonError) as err:
        commander.command("bring me something to eat", checks="heuristic")
    assert err.value.code == "unknown_target"
    assert '"food" names a kind of object (labels ending in apple, banana, ' in str(err.value), str(err.value)
