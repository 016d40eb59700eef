"""Figures 5 and 6 drawn from a plan built out of the paper-exp1 fixture."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import matplotlib.image
from conftest import load_fixture

from clearway.accessibility import histogram, sector_angles
from clearway.plots import Handling, handlings_from_plan, handlings_from_tree, plot_explain, plot_plan

ALPHA = math.radians(5)


def _histograms(objects: list[dict[str, Any]], target: str, removed: list[str]) -> list[dict[str, Any]]:
    t = next(o for o in objects if o["id"] == target)
    others = [o for o in objects if o["id"] != target]
    out = []
    for arm in ("right", "left"):
        p = histogram(t, others, arm)
        out.append({"object": target, "arm": arm, "removed": list(removed), "phi": sector_angles(), "p": p,
                    "open": [v < 0.04 for v in p], "ik": [v < 0.04 if i % 3 else None for i, v in enumerate(p)],
                    "collision_free": [i % 4 != 0 for i in range(len(p))], "threshold": 0.04})
    return out


def paper_plan() -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """A plan shaped like the daemon's for paper-exp1, with the fixture's expected removals."""
    fixture = load_fixture("paper-exp1")
    objects = fixture["scene"]["objects"]
    expect = fixture["expect_heuristic"]
    state = copy.deepcopy(objects)
    histograms = _histograms(state, "T", [])
    steps = []
    removed: list[str] = []
    for r in expect["removals"]:
        steps.append({"action": "remove", "object": r["id"], "arm": r["arm"], "sector": r["sector"],
                      "phi": (r["sector"] + 0.5) * ALPHA, "p": 0.001, "place": r["place"], "waypoints": []})
        for o in state:
            if o["id"] == r["id"]:
                o["position"] = [r["place"][0], r["place"][1], 0.0]
        removed.append(r["id"])
        histograms += _histograms(state, "T", removed)
    t = expect["target"]
    steps.append({"action": "grasp", "object": "T", "arm": t["arm"], "sector": t["sector"],
                  "phi": (t["sector"] + 0.5) * ALPHA, "p": t["p"], "waypoints": []})
    nodes = [{"id": 0, "leaf": False}, {"id": 1, "parent": 0, "leaf": False, "removal":
             {"object": "1", "arm": "right", "sector": 9, "p": 0.001, "place": [0.4, -0.6]}},
             {"id": 2, "parent": 0, "leaf": False, "removal":
             {"object": "0", "arm": "right", "sector": 3, "p": 0.002, "place": [0.3, 0.3]}},
             {"id": 3, "parent": 1, "leaf": True, "removal":
             {"object": "2", "arm": "right", "sector": 11, "p": 0.002, "place": [0.75, -0.25]}}]
    tree = {"nodes": nodes, "edges": [], "leaves": [3], "chosen_leaf": 3}
    plan = {"plan_id": "p1", "world_revision": 1, "status": "ok", "target": "T", "arms": ["right"],
            "checks": "heuristic", "steps": steps, "diagnostics": {"tree": tree, "histograms": histograms}}
    return plan, objects


def test_handlings_follow_the_plan_and_the_tree() -> None:
    plan, _ = paper_plan()
    from_plan = handlings_from_plan(plan)
    assert [h.object for h in from_plan] == ["1", "2", "T"]
    assert from_plan[-1].place is None and from_plan[0].place == (0.4, -0.6)
    from_tree = handlings_from_tree(plan["diagnostics"]["tree"])
    assert from_tree == [Handling("1", "right", 9.5 * ALPHA, (0.4, -0.6)),
                         Handling("2", "right", 11.5 * ALPHA, (0.75, -0.25))]
    assert handlings_from_tree({"nodes": [{"id": 0}], "leaves": []}) == []


def test_plan_figure_is_written(tmp_path: Path) -> None:
    plan, objects = paper_plan()
    out = plot_plan(plan, objects, tmp_path / "plan.png")
    image = matplotlib.image.imread(out)
    height, width = image.shape[:2]
    assert width > 1200 and height > 600
    # Not blank: many distinct colours were drawn.
    assert len({tuple(px) for px in image[::7, ::7].reshape(-1, image.shape[2]).tolist()}) > 50


def test_explain_and_infeasible_figures_are_written(tmp_path: Path) -> None:
    plan, objects = paper_plan()
    explain = {"object": "T", "world_revision": 1, "histograms": plan["diagnostics"]["histograms"][:2],
               "reachability": [], "tree": plan["diagnostics"]["tree"]}
    assert plot_explain(explain, objects, tmp_path / "explain.png").stat().st_size > 10_000
    walled = load_fixture("walled")["scene"]["objects"]
    infeasible = {"plan_id": "p2", "status": "infeasible", "target": "bottle_1", "steps": [],
                  "reason": {"code": "unmovable_blocker", "message": "posts block every sector"},
                  "diagnostics": {"tree": {"nodes": [{"id": 0}], "edges": [], "leaves": []}, "histograms": []}}
    assert plot_plan(infeasible, walled, tmp_path / "walled.png").stat().st_size > 10_000
