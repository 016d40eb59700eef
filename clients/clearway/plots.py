"""The paper's figures 5 and 6 from plans and explain replies, drawn with matplotlib (Agg).

Figure 5: a top view of the scene with the removal order and the chosen approach directions.
Figure 6: the target's accessibility curves p(phi) per arm, one curve per state (the root,
then after each removal), with the threshold line and the IK and collision flags per sector.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.patches as mpatches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from clearway.scene import approach_direction, footprint_radius  # noqa: E402

DEFAULT_TABLE: dict[str, Any] = {"x": [0.30, 1.10], "y": [-0.80, 0.80], "thickness": 0.05}
DEFAULT_ALPHA = math.radians(5.0)
ARM_COLORS = {"right": "tab:blue", "left": "tab:orange"}
# Formats matplotlib lists that are no pictures to look at (raw, rgba: bare pixel dumps) or
# that need more than matplotlib (pgf: a LaTeX installation).
_NOT_PICTURES = frozenset({"pgf", "raw", "rgba"})


def picture_formats() -> list[str]:
    """The file extensions a figure can be written as (png, pdf, svg, ...)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    return sorted(set(FigureCanvasAgg.get_supported_filetypes()) - _NOT_PICTURES)


def check_output_path(path: str | Path) -> Path:
    """`path` if a figure can be written there; else `ValueError` saying why.

    Checked before any work is done, so that a plan is not made for a figure that cannot be
    saved. The extension names the format: without one matplotlib would write `path.png`,
    a file the caller did not name.
    """
    out = Path(path)
    formats = picture_formats()
    ext = out.suffix.lower().lstrip(".")
    known = ", ".join(f".{f}" for f in formats)
    if out.is_dir():
        raise ValueError(f"{str(path)!r} is a directory, not a file name")
    if not ext:
        raise ValueError(f"{str(path)!r} has no extension to name the picture format ({known})")
    if ext not in formats:
        raise ValueError(f"{str(path)!r}: .{ext} is not a picture format matplotlib writes ({known})")
    folder = out.parent
    if not folder.exists():
        raise ValueError(f"{str(path)!r}: the directory {str(folder)!r} does not exist")
    if not folder.is_dir():
        raise ValueError(f"{str(path)!r}: {str(folder)!r} is not a directory")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"{str(path)!r}: the directory {str(folder)!r} is not writable")
    if out.exists() and not os.access(out, os.W_OK):
        raise ValueError(f"{str(path)!r} exists and is not writable")
    return out


@dataclass(frozen=True)
class Handling:
    """One grasp drawn on the top view: an object taken by `arm` at sector angle `phi`,
    then put at `place` (a removal) or lifted (the target, `place` None)."""

    object: str
    arm: str
    phi: float
    place: tuple[float, float] | None


def handlings_from_plan(plan: Mapping[str, Any]) -> list[Handling]:
    """The plan's steps, in order."""
    out = []
    for step in plan.get("steps", []):
        place = step.get("place")
        out.append(Handling(str(step["object"]), str(step["arm"]), float(step["phi"]),
                            None if place is None else (float(place[0]), float(place[1]))))
    return out


def handlings_from_tree(tree: Mapping[str, Any], alpha: float = DEFAULT_ALPHA) -> list[Handling]:
    """The removals on the path from the root to the tree's chosen leaf (none without one)."""
    leaf = tree.get("chosen_leaf")
    if leaf is None:
        return []
    nodes = {int(n["id"]): n for n in tree.get("nodes", [])}
    path = []
    node = nodes.get(int(leaf))
    while node is not None and node.get("removal") is not None:
        path.append(node["removal"])
        parent = node.get("parent")
        node = None if parent is None else nodes.get(int(parent))
    out = []
    for removal in reversed(path):
        place = removal["place"]
        out.append(Handling(str(removal["object"]), str(removal["arm"]),
                            (int(removal["sector"]) + 0.5) * alpha, (float(place[0]), float(place[1]))))
    return out


def _footprint_patch(obj: Mapping[str, Any], xy: tuple[float, float], **style: Any) -> mpatches.Patch:
    """The footprint in plot coordinates (horizontal = world y, vertical = world x)."""
    shape = obj["shape"]
    x, y = xy
    if shape["type"] == "cylinder":
        return mpatches.Circle((y, x), float(shape["radius"]), **style)
    sx, sy = float(shape["size"][0]), float(shape["size"][1])
    yaw = float(shape.get("yaw", 0.0))
    corners = []
    for cx, cy in ((sx, sy), (-sx, sy), (-sx, -sy), (sx, -sy)):
        wx = x + 0.5 * (cx * math.cos(yaw) - cy * math.sin(yaw))
        wy = y + 0.5 * (cx * math.sin(yaw) + cy * math.cos(yaw))
        corners.append((wy, wx))
    return mpatches.Polygon(corners, closed=True, **style)


def draw_top_view(
    ax: Axes,
    objects: Sequence[Mapping[str, Any]],
    target: str | None,
    handlings: Sequence[Handling],
    table: Mapping[str, Any] | None = None,
    title: str = "top view",
) -> None:
    """Figure 5: footprints, the target highlighted, removals numbered with arrows to their
    placements, and an approach arrow at each grasped object, coloured by arm.

    The view is from above with the robot at the bottom: world x points up, world y to the left.
    """
    used: Mapping[str, Any] = table or DEFAULT_TABLE
    tx, ty = used["x"], used["y"]
    ax.add_patch(mpatches.Rectangle((ty[0], tx[0]), ty[1] - ty[0], tx[1] - tx[0],
                                    facecolor="#f3eee4", edgecolor="#a89f8c", zorder=0))
    by_id = {str(o["id"]): o for o in objects}
    order = {h.object: i + 1 for i, h in enumerate(handlings) if h.place is not None}
    for object_id, obj in by_id.items():
        x, y = float(obj["position"][0]), float(obj["position"][1])
        if object_id == target:
            style = {"facecolor": "#7ed957", "edgecolor": "darkgreen", "linewidth": 2.5}
        elif object_id in order:
            style = {"facecolor": "#c9d6ea", "edgecolor": "navy", "linewidth": 1.5}
        elif not obj.get("movable", True):
            style = {"facecolor": "#555555", "edgecolor": "black", "linewidth": 1.0, "hatch": "//"}
        else:
            style = {"facecolor": "#d9d9d9", "edgecolor": "#666666", "linewidth": 1.0}
        ax.add_patch(_footprint_patch(obj, (x, y), zorder=2, **style))
        label = f"{order[object_id]}" if object_id in order else ""
        ax.annotate(object_id, (y, x), xytext=(0, -14), textcoords="offset points",
                    ha="center", fontsize=6, color="#333333", zorder=5)
        if label:
            ax.annotate(label, (y, x), ha="center", va="center", fontsize=10,
                        fontweight="bold", color="navy", zorder=6)
    for h in handlings:
        found = by_id.get(h.object)
        if found is None:
            continue
        obj = found
        x, y = float(obj["position"][0]), float(obj["position"][1])
        r = footprint_radius(obj)
        ux, uy = approach_direction((x, y), h.arm, h.phi)
        color = ARM_COLORS.get(h.arm, "black")
        start = (y + uy * (r + 0.10), x + ux * (r + 0.10))
        end = (y + uy * (r + 0.005), x + ux * (r + 0.005))
        ax.annotate("", xy=end, xytext=start, zorder=7,
                    arrowprops={"arrowstyle": "-|>", "color": color, "linewidth": 2.0,
                                "mutation_scale": 14})
        if h.place is not None:
            px, py = h.place
            ax.add_patch(_footprint_patch(obj, (px, py), zorder=2, facecolor="none",
                                          edgecolor="navy", linestyle="--", linewidth=1.2))
            ax.annotate(f"{order[h.object]}", (py, px), ha="center", va="center", fontsize=9,
                        color="navy", zorder=6)
            ax.annotate("", xy=(py, px), xytext=(y, x), zorder=4,
                        arrowprops={"arrowstyle": "->", "color": "navy", "linestyle": ":",
                                    "linewidth": 1.2, "shrinkA": 8, "shrinkB": 8})
    handles = [mpatches.Patch(facecolor="#7ed957", edgecolor="darkgreen", label="target"),
               mpatches.Patch(facecolor="#c9d6ea", edgecolor="navy", label="removed (order)"),
               mpatches.Patch(facecolor="#555555", hatch="//", label="unmovable")]
    handles += [mpatches.FancyArrow(0, 0, 1, 0, color=c, label=f"approach, {arm} arm")
                for arm, c in ARM_COLORS.items()]
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.9)
    xs = [float(o["position"][0]) for o in objects] + [h.place[0] for h in handlings if h.place]
    ys = [float(o["position"][1]) for o in objects] + [h.place[1] for h in handlings if h.place]
    if xs:
        margin = 0.15
        span = max(max(xs) - min(xs), max(ys) - min(ys)) / 2 + margin
        mx, my = (max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2
        ax.set_xlim(my + span, my - span)
        ax.set_ylim(mx - span, mx + span)
    else:
        ax.set_xlim(ty[1] + 0.05, min(ty[0], -0.05) - 0.05)
        ax.set_ylim(-0.08, tx[1] + 0.05)
    ax.set_aspect("equal")
    ax.set_xlabel("world y (m), robot's left to the left")
    ax.set_ylabel("world x (m), away from the robot")
    ax.set_title(title)
    ax.grid(True, linewidth=0.3, alpha=0.5)


def _state_label(removed: Sequence[str]) -> str:
    return "root" if not removed else "after removing " + ", ".join(removed)


def draw_histograms(fig: Figure, histograms: Sequence[Mapping[str, Any]], slot: Any) -> list[Axes]:
    """Figure 6 in `slot` (a GridSpec cell): per arm, p(phi) curves per state with the
    threshold line, and under them a strip of IK and collision flags per sector and state
    (green: passed, red: failed, grey: not evaluated)."""
    arms = [a for a in ("right", "left") if any(h["arm"] == a for h in histograms)]
    if not arms:
        ax = fig.add_subplot(slot)
        ax.text(0.5, 0.5, "no histograms", ha="center", va="center")
        ax.set_axis_off()
        return [ax]
    outer = slot.subgridspec(1, len(arms), wspace=0.25)
    axes = []
    for col, arm in enumerate(arms):
        hists = [h for h in histograms if h["arm"] == arm]
        inner = outer[0, col].subgridspec(2, 1, height_ratios=[3.0, 0.3 * len(hists) + 0.3], hspace=0.06)
        ax = fig.add_subplot(inner[0])
        flags = fig.add_subplot(inner[1], sharex=ax)
        cmap = plt.get_cmap("viridis")
        for k, h in enumerate(hists):
            color = cmap(k / max(1, len(hists) - 1)) if len(hists) > 1 else "tab:blue"
            phi = [math.degrees(v) for v in h["phi"]]
            ax.plot(phi, h["p"], marker="o", markersize=3, color=color, label=_state_label(h["removed"]))
            opened = [(f, p) for f, p, o in zip(phi, h["p"], h["open"]) if o]
            if opened:
                ax.scatter([f for f, _ in opened], [p for _, p in opened], s=28, facecolors="none",
                           edgecolors=color, zorder=4)
            for row, (name, values) in enumerate((("IK", h["ik"]), ("coll. free", h["collision_free"]))):
                yrow = k * 2 + row
                cols = ["#bbbbbb" if v is None else ("#2ca02c" if v else "#d62728") for v in values]
                flags.scatter(phi, [yrow] * len(phi), c=cols, marker="s", s=22)
        threshold = hists[0]["threshold"]
        ax.axhline(threshold, color="red", linestyle="--", linewidth=1.0, label=f"threshold t = {threshold:g}")
        ax.set_title(f"{arm} arm: accessibility of {hists[0]['object']}")
        ax.set_ylabel("p(phi)")
        ax.legend(fontsize=7)
        ax.grid(True, linewidth=0.3, alpha=0.5)
        plt.setp(ax.get_xticklabels(), visible=False)
        labels = []
        for h in hists:
            short = "root" if not h["removed"] else "-" + ",".join(h["removed"])
            labels += [f"{short} IK", f"{short} coll"]
        flags.set_yticks(range(len(labels)))
        flags.set_yticklabels(labels, fontsize=6)
        flags.set_ylim(len(labels) - 0.5, -0.5)
        flags.set_xlabel("approach angle phi (deg); hollow circles: open sectors;\n"
                         "flags: green passed, red failed, grey not evaluated", fontsize=8)
        flags.set_xlim(0, 90)
        axes += [ax, flags]
    return axes


def plot_plan(plan: Mapping[str, Any], objects: Sequence[Mapping[str, Any]], path: str | Path,
              table: Mapping[str, Any] | None = None) -> Path:
    """Figures 5 and 6 of one plan, drawn on the scene it was made for; writes a PNG."""
    title = f"plan {plan.get('plan_id') or '(offline)'}: {plan.get('status')} for {plan.get('target')}"
    if plan.get("status") != "ok" and plan.get("reason"):
        title += f"\n{plan['reason'].get('code')}: {plan['reason'].get('message', '')[:90]}"
    return _render(objects, str(plan.get("target")), handlings_from_plan(plan),
                   plan.get("diagnostics", {}).get("histograms", []), path, title, table)


def plot_explain(explain: Mapping[str, Any], objects: Sequence[Mapping[str, Any]], path: str | Path,
                 table: Mapping[str, Any] | None = None) -> Path:
    """Figures 5 and 6 of an explain reply: the removal path to its chosen leaf, if any."""
    title = f"explain {explain.get('object')} (world revision {explain.get('world_revision')})"
    if explain.get("infeasible"):
        title += f"\n{explain['infeasible'].get('code')}: {explain['infeasible'].get('message', '')[:90]}"
    return _render(objects, str(explain.get("object")), handlings_from_tree(explain.get("tree", {})),
                   explain.get("histograms", []), path, title, table)


def _render(objects: Sequence[Mapping[str, Any]], target: str, handlings: Sequence[Handling],
            histograms: Sequence[Mapping[str, Any]], path: str | Path, title: str,
            table: Mapping[str, Any] | None) -> Path:
    fig = plt.figure(figsize=(16, 7.5), dpi=110)
    grid = fig.add_gridspec(1, 2, width_ratios=[1.0, 1.5], wspace=0.12)
    draw_top_view(fig.add_subplot(grid[0, 0]), objects, target, handlings, table, "top view (fig. 5)")
    draw_histograms(fig, histograms, grid[0, 1])
    fig.suptitle(title, fontsize=11)
    out = Path(path)
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)
    return out
