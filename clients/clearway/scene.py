"""Scene documents: loading fixture files and the geometry the clients need."""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

Scene = dict[str, Any]
"""A scene as on the wire: `{"objects": [...], ...}`."""


def load_scene(source: str | Path | Mapping[str, Any]) -> Scene:
    """A scene from a file or a dict; a fixture file (`{"scene": {...}, ...}`) yields its scene."""
    if isinstance(source, Mapping):
        doc: Any = copy.deepcopy(dict(source))
    else:
        doc = json.loads(Path(source).read_text(encoding="utf-8"))
    if isinstance(doc, dict) and "scene" in doc and "objects" not in doc:
        doc = doc["scene"]
    if not isinstance(doc, dict) or not isinstance(doc.get("objects"), list):
        raise ValueError("a scene is a JSON object with an 'objects' list")
    return doc


def footprint_radius(obj: Mapping[str, Any]) -> float:
    """The radius of the circle around an object's footprint (method.md, World)."""
    shape = obj["shape"]
    if shape["type"] == "cylinder":
        return float(shape["radius"])
    sx, sy = shape["size"][0], shape["size"][1]
    return 0.5 * math.hypot(sx, sy)


def approach_direction(center: tuple[float, float], arm: str, phi: float) -> tuple[float, float]:
    """The outward unit direction u of sector angle `phi` for `arm` at `center` (method.md, G).

    The hand approaches the object along -u.
    """
    cx, cy = center
    norm = math.hypot(cx, cy)
    yx, yy = (cx / norm, cy / norm) if norm > 0 else (1.0, 0.0)
    xx, xy = yy, -yx
    sign = 1.0 if arm == "right" else -1.0
    return (
        sign * math.cos(phi) * xx - math.sin(phi) * yx,
        sign * math.cos(phi) * xy - math.sin(phi) * yy,
    )
