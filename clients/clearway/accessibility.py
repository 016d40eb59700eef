"""The accessibility histogram of method.md (equations 1 to 3, corrected), in plain Python.

An independent reference for the daemon's numbers: tests compare the daemon's diagnostic
histograms against it, and it against the fixtures' reference histograms.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from clearway.scene import footprint_radius


@dataclass(frozen=True)
class HistogramParams:
    """The method's constants, with method.md's defaults."""

    alpha: float = math.radians(5.0)
    sigma_d: float = 0.175
    p_b: float = 0.02
    threshold: float = 0.04


def sector_angles(params: HistogramParams = HistogramParams()) -> list[float]:
    """phi_i = (i + 0.5) * alpha for the n = 90 deg / alpha sectors of G."""
    n = round((math.pi / 2) / params.alpha)
    return [(i + 0.5) * params.alpha for i in range(n)]


def _wrap(angle: float) -> float:
    """Wraps to (-pi, pi]."""
    wrapped = math.fmod(angle + math.pi, 2 * math.pi)
    if wrapped <= 0:
        wrapped += 2 * math.pi
    return wrapped - math.pi


def histogram(
    target: Mapping[str, Any],
    others: Sequence[Mapping[str, Any]],
    arm: str,
    params: HistogramParams = HistogramParams(),
) -> list[float]:
    """p(i) for every sector of `arm` around `target`, with `others` the other table objects."""
    cx, cy = float(target["position"][0]), float(target["position"][1])
    norm = math.hypot(cx, cy)
    yx, yy = cx / norm, cy / norm
    xx, xy = yy, -yx
    r_t = footprint_radius(target)
    phis = sector_angles(params)
    quarter = math.pi / 4
    p = [params.p_b * abs(quarter - phi) / quarter for phi in phis]
    for obj in others:
        vx, vy = float(obj["position"][0]) - cx, float(obj["position"][1]) - cy
        big_d = math.hypot(vx, vy)
        r_k = footprint_radius(obj)
        d = max(0.0, big_d - r_t - r_k)
        along_x, along_y = vx * xx + vy * xy, vx * yx + vy * yy
        theta = math.atan2(-along_y, along_x if arm == "right" else -along_x)
        sigma_s = max(1.0, 2 * math.asin(min(1.0, r_k / big_d)) / params.alpha) if big_d > 0 else 1.0
        scale = 1.0 / (2 * math.pi * params.sigma_d * sigma_s)
        for i, phi in enumerate(phis):
            s = _wrap(phi - theta) / params.alpha
            p[i] += scale * math.exp(-((d / params.sigma_d) ** 2 + (s / sigma_s) ** 2))
    return p
