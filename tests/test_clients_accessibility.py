"""The Python reference histogram against the fixtures' reference histograms and by hand."""

import math

import pytest
from conftest import FIXTURE_NAMES, load_fixture

from clearway.accessibility import histogram, sector_angles
from clearway.scene import approach_direction, footprint_radius


@pytest.mark.parametrize("name", FIXTURE_NAMES)
@pytest.mark.parametrize("arm", ["right", "left"])
def test_matches_fixture_reference(name: str, arm: str) -> None:
    fixture = load_fixture(name)
    objects = fixture["scene"]["objects"]
    target = next(o for o in objects if o["id"] == fixture["request"]["target"])
    others = [o for o in objects if o["id"] != target["id"]]
    got = histogram(target, others, arm)
    want = fixture["reference_histograms_at_root"][arm]
    assert len(got) == len(want) == 18
    for i, (g, w) in enumerate(zip(got, want)):
        assert abs(g - w) < 1e-9, f"{name} {arm} sector {i}: {g} != {w}"


def test_lone_object_has_only_the_middle_preference() -> None:
    target = {"id": "T", "position": [0.6, 0.0, 0.0], "shape": {"type": "cylinder", "radius": 0.03, "height": 0.2}}
    p = histogram(target, [], "right")
    assert p[0] == pytest.approx(0.02 * 42.5 / 45, abs=1e-15)
    assert p[8] == pytest.approx(0.02 * 2.5 / 45, abs=1e-15)
    assert p[17] == pytest.approx(0.02 * 42.5 / 45, abs=1e-15)
    assert [round(math.degrees(a), 6) for a in sector_angles()][:3] == [2.5, 7.5, 12.5]


def test_one_obstacle_term_by_hand() -> None:
    # Target straight ahead; obstacle straight towards the robot from it (theta = 90 deg for
    # both arms), touching gap d = 0.1 m, r_k = 0.05 m at D = 0.18 m.
    target = {"id": "T", "position": [0.6, 0.0, 0.0], "shape": {"type": "cylinder", "radius": 0.03, "height": 0.2}}
    obstacle = {"id": "o", "position": [0.42, 0.0, 0.0], "shape": {"type": "cylinder", "radius": 0.05, "height": 0.2}}
    alpha = math.radians(5)
    sigma_s = max(1.0, 2 * math.asin(0.05 / 0.18) / alpha)
    for arm in ("right", "left"):
        p = histogram(target, [obstacle], arm)
        phi = 87.5
        s = (phi - 90.0) / 5.0
        want = 0.02 * 42.5 / 45 + 1 / (2 * math.pi * 0.175 * sigma_s) * math.exp(-((0.1 / 0.175) ** 2 + (s / sigma_s) ** 2))
        assert p[17] == pytest.approx(want, abs=1e-12)


def test_box_footprint_and_approach_direction() -> None:
    box = {"shape": {"type": "box", "size": [0.06, 0.08, 0.1], "yaw": 0.3}}
    assert footprint_radius(box) == pytest.approx(0.05)
    # Straight ahead: the right arm's sector 0 points to the robot's right, its last one
    # towards the robot; the left arm mirrors it.
    ux, uy = approach_direction((0.6, 0.0), "right", math.radians(2.5))
    assert uy < -0.99 and ux < 0
    ux, uy = approach_direction((0.6, 0.0), "right", math.radians(87.5))
    assert ux < -0.99 and uy < 0
    ux, uy = approach_direction((0.6, 0.0), "left", math.radians(2.5))
    assert uy > 0.99 and ux < 0
