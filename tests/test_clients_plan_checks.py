"""The end-to-end plan checker itself: a plan made by method.md's formulas passes, and each
kind of defect is caught."""

from __future__ import annotations

import copy
import math
from typing import Any, Callable

import pytest
from conftest import ALPHA, check_plan_structure, load_fixture, rotate

from clearway.scene import approach_direction, footprint_radius

LIMITS = {"torso_joint1": (-2.0, 2.0), "right_arm_joint1": (-2.9, 2.9), "left_arm_joint1": None}
JOINTS = {"torso_joint1": 0.0, "right_arm_joint1": 0.5, "left_arm_joint1": 7.0}


def _quaternion(u: tuple[float, float]) -> list[float]:
    """TCP axes of method.md: z = -u, x = world up, y = z cross x; as [x, y, z, w]."""
    x, z = (0.0, 0.0, 1.0), (-u[0], -u[1], 0.0)
    y = (z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0])
    m = [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]
    trace = m[0][0] + m[1][1] + m[2][2]
    if trace > 0:
        s = 2 * math.sqrt(trace + 1)
        return [(m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s, s / 4]
    i = max(range(3), key=lambda k: m[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2 * math.sqrt(1 + m[i][i] - m[j][j] - m[k][k])
    q = [0.0, 0.0, 0.0, (m[k][j] - m[j][k]) / s]
    q[i] = s / 4
    q[j] = (m[j][i] + m[i][j]) / s
    q[k] = (m[k][i] + m[i][k]) / s
    return q


def _step(obj: dict[str, Any], action: str, arm: str, sector: int, place: list[float] | None) -> dict[str, Any]:
    phi = (sector + 0.5) * ALPHA
    c = obj["position"]
    u = approach_direction((c[0], c[1]), arm, phi)
    r = footprint_radius(obj) + 0.02
    h = obj["shape"]["height"]
    g = [c[0] + r * u[0], c[1] + r * u[1], c[2] + min(0.5 * h, h - 0.02)]
    q = _quaternion(u)
    poses = {"pregrasp": [g[0] + 0.1 * u[0], g[1] + 0.1 * u[1], g[2]], "grasp": g, "lift": [g[0], g[1], g[2] + 0.05]}
    names = ["pregrasp", "grasp", "lift"]
    if place is not None:
        p = [g[0] + place[0] - c[0], g[1] + place[1] - c[1], g[2]]
        poses.update({"place_above": [p[0], p[1], p[2] + 0.05], "place": p,
                      "retreat": [p[0] + 0.1 * u[0], p[1] + 0.1 * u[1], p[2]]})
        names += ["place_above", "place", "retreat"]
    step = {"action": action, "object": obj["id"], "arm": arm, "sector": sector, "phi": phi, "p": 0.001,
            "waypoints": [{"name": n, "tcp": {"position": poses[n], "quaternion": q}, "joints": dict(JOINTS)}
                          for n in names]}
    if place is not None:
        step["place"] = place
    return step


def _good_plan() -> tuple[dict[str, Any], dict[str, Any]]:
    scene = load_fixture("paper-exp1")["scene"]
    objects = {o["id"]: copy.deepcopy(o) for o in scene["objects"]}
    steps = [_step(objects["1"], "remove", "right", 9, [0.4, -0.6]),
             _step(objects["2"], "remove", "right", 11, [0.75, -0.25]),
             _step(objects["T"], "grasp", "right", 10, None)]
    plan = {"plan_id": "p-1", "status": "ok", "target": "T", "arms": ["right"], "checks": "full", "steps": steps}
    return plan, scene


def test_quaternion_helper_gives_the_method_axes() -> None:
    u = approach_direction((0.6, -0.2), "right", 0.7)
    q = _quaternion(u)
    assert rotate(q, (1, 0, 0)) == pytest.approx((0, 0, 1), abs=1e-12)
    assert rotate(q, (0, 0, 1)) == pytest.approx((-u[0], -u[1], 0), abs=1e-12)


def test_a_plan_by_the_method_passes() -> None:
    plan, scene = _good_plan()
    check_plan_structure(plan, scene, "T", LIMITS)


def _set(path: list[Any], value: Any) -> Callable[[dict[str, Any]], None]:
    def apply(plan: dict[str, Any]) -> None:
        node: Any = plan
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return apply


DEFECTS: dict[str, Callable[[dict[str, Any]], None]] = {
    "phi off its sector": _set(["steps", 0, "phi"], 9.0 * ALPHA),
    "quaternion not unit": _set(["steps", 2, "waypoints", 1, "tcp", "quaternion"], [0.0, 0.0, 0.0, 1.1]),
    "joint missing": lambda p: p["steps"][1]["waypoints"][0]["joints"].pop("torso_joint1"),
    "joint beyond its limit": _set(["steps", 0, "waypoints", 2, "joints", "right_arm_joint1"], 3.0),
    "joint not finite": _set(["steps", 0, "waypoints", 2, "joints", "left_arm_joint1"], float("nan")),
    "waypoints out of order": lambda p: p["steps"][0]["waypoints"].reverse(),
    "grasp without lift": lambda p: p["steps"][2]["waypoints"].pop(),
    "target removed": _set(["steps", 0, "object"], "T"),
    "unmovable removed": lambda p: None,
    "removal of the wrong object": _set(["steps", 0, "object"], "0"),
    "grasp TCP off": _set(["steps", 2, "waypoints", 1, "tcp", "position"], [0.6, -0.2, 0.125]),
    "arm not allowed": _set(["steps", 2, "arm"], "left"),
    "place pose off": _set(["steps", 1, "waypoints", 4, "tcp", "position"], [0.0, 0.0, 0.0]),
    "last step not the grasp": lambda p: p["steps"].pop(),
}


@pytest.mark.parametrize("defect", sorted(DEFECTS))
def test_each_defect_is_caught(defect: str) -> None:
    plan, scene = _good_plan()
    if defect == "unmovable removed":
        scene = copy.deepcopy(scene)
        next(o for o in scene["objects"] if o["id"] == "1")["movable"] = False
    DEFECTS[defect](plan)
    with pytest.raises(AssertionError):
        check_plan_structure(plan, scene, "T", LIMITS)
