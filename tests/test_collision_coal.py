"""Cross-check of `clearwayd collision` against coal (Pinocchio's collision library).

On 2000 random in-limit configurations (half over the full limits, half near their middle)
against random scenes of 3 to 20 objects near the robot (plus the default table), the free/colliding verdicts, the set of pairs within the margin
and the distances of every checked pair must agree with coal. The checked pairs are those the
tool's `info` lists (self pairs after its allowed matrix; every link with geometry against the
table and every object). A pair collides when its distance is below the margin; samples whose
closest pair is within 1e-6 of the margin are skipped.

Robots: a small two-arm robot written here (boxes, cylinders, spheres, a mimic joint) and the
project's Justin URDF once it carries collision geometry.
"""

import json
import math
import os
import pathlib
import subprocess
import xml.etree.ElementTree as ET

import coal
import numpy as np
import pinocchio as pin
import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
JUSTIN = REPO / "config" / "robots" / "justin.urdf"
SAMPLES = 2000
MARGIN = 0.01
BOUNDARY = 1e-6
DISTANCE_TOLERANCE = 1e-6
TABLE = {"x": [0.30, 1.10], "y": [-0.80, 0.80], "thickness": 0.05}

# The toy robot the Rust collision tests use too (one file, so both check the same robot).
TOY_URDF = (pathlib.Path(__file__).resolve().parent / "fixtures" / "robots" / "toy.urdf").read_text()


def binary():
    if os.environ.get("CLEARWAYD_BIN"):
        return os.environ["CLEARWAYD_BIN"]
    if os.environ.get("CARGO_TARGET_DIR"):
        candidate = pathlib.Path(os.environ["CARGO_TARGET_DIR"]) / "debug" / "clearwayd"
        if candidate.exists():
            return str(candidate)
    return str(REPO / "target" / "debug" / "clearwayd")


def justin_has_geometry():
    return JUSTIN.exists() and ET.parse(JUSTIN).getroot().find("link/collision") is not None


ROBOTS = ["toy"] + (["justin"] if justin_has_geometry() else [])


class Tool:
    """One `clearwayd collision` process, spoken to line by line."""

    def __init__(self, urdf_path):
        self.proc = subprocess.Popen(
            [binary(), "collision", "--urdf", str(urdf_path)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )

    def ask(self, request):
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self):
        self.proc.stdin.close()
        assert self.proc.wait(timeout=30) == 0


class Reference:
    """The same robot in Pinocchio with coal shapes, plus the table and objects."""

    def __init__(self, urdf_path):
        self.model, self.geom, _ = pin.buildModelsFromUrdf(str(urdf_path))
        self.data = self.model.createData()
        self.gdata = self.geom.createData()
        self.link_geoms = {}
        for i, g in enumerate(self.geom.geometryObjects):
            self.link_geoms.setdefault(self.model.frames[g.parentFrame].name, []).append(i)
        self.mimic = {}
        for j in ET.parse(urdf_path).getroot().findall("joint"):
            m = j.find("mimic")
            if m is not None:
                self.mimic[j.get("name")] = (
                    m.get("joint"),
                    float(m.get("multiplier", "1")),
                    float(m.get("offset", "0")),
                )
        # coal's GJK with its default (relative) stopping rule is off by about 1e-6 m on some
        # cylinder pairs; stop on an absolute duality gap instead.
        self.request = coal.DistanceRequest()
        self.request.gjk_tolerance = 1e-12
        self.request.gjk_max_iterations = 1000
        self.request.gjk_convergence_criterion = coal.GJKConvergenceCriterion.DualityGap
        self.request.gjk_convergence_criterion_type = coal.GJKConvergenceCriterionType.Absolute
        self.request.abs_err = 0.0
        self.request.rel_err = 0.0

    def limits(self, name):
        jid = self.model.getJointId(name)
        i = self.model.idx_qs[jid]
        return self.model.lowerPositionLimit[i], self.model.upperPositionLimit[i]

    def pose(self, q):
        values = dict(q)
        for name, (leader, mult, off) in self.mimic.items():
            base = leader
            total_mult, total_off = mult, off
            while base in self.mimic:
                nxt, m2, o2 = self.mimic[base]
                total_off += total_mult * o2
                total_mult *= m2
                base = nxt
            values[name] = total_mult * q[base] + total_off
        qv = pin.neutral(self.model)
        for name, value in values.items():
            jid = self.model.getJointId(name)
            j = self.model.joints[jid]
            if j.nq == 1:
                qv[j.idx_q] = value
            else:
                qv[j.idx_q] = math.cos(value)
                qv[j.idx_q + 1] = math.sin(value)
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata, qv)

    def transform(self, i):
        m = self.gdata.oMg[i]
        return coal.Transform3s(m.rotation, m.translation)

    def distance(self, g1, t1, g2, t2):
        result = coal.DistanceResult()
        return coal.distance(g1, t1, g2, t2, self.request, result)

    def link_link(self, a, b):
        return min(
            self.distance(self.geom.geometryObjects[i].geometry, self.transform(i),
                          self.geom.geometryObjects[j].geometry, self.transform(j))
            for i in self.link_geoms[a]
            for j in self.link_geoms[b]
        )

    def link_body(self, a, body):
        shape, tf = body
        return min(self.distance(self.geom.geometryObjects[i].geometry, self.transform(i), shape, tf)
                   for i in self.link_geoms[a])


def env_bodies(objects):
    bodies = {}
    for o in objects:
        x, y, z = o["position"]
        s = o["shape"]
        if s["type"] == "cylinder":
            shape = coal.Cylinder(s["radius"], s["height"])
            tf = coal.Transform3s(np.eye(3), np.array([x, y, z + s["height"] / 2]))
        else:
            sx, sy, sz = s["size"]
            c, si = math.cos(s["yaw"]), math.sin(s["yaw"])
            rot = np.array([[c, -si, 0.0], [si, c, 0.0], [0.0, 0.0, 1.0]])
            shape = coal.Box(sx, sy, sz)
            tf = coal.Transform3s(rot, np.array([x, y, z + sz / 2]))
        bodies[o["id"]] = (shape, tf)
    (x0, x1), (y0, y1), t = TABLE["x"], TABLE["y"], TABLE["thickness"]
    bodies["table"] = (coal.Box(x1 - x0, y1 - y0, t),
                       coal.Transform3s(np.eye(3), np.array([(x0 + x1) / 2, (y0 + y1) / 2, -t / 2])))
    return bodies


def random_scene(rng):
    objects = []
    for i in range(int(rng.integers(3, 21))):
        position = [float(rng.uniform(0.32, 0.85)), float(rng.uniform(-0.55, 0.55)), 0.0]
        if rng.random() < 0.5:
            shape = {"type": "cylinder", "radius": float(rng.uniform(0.02, 0.06)),
                     "height": float(rng.uniform(0.05, 0.3))}
        else:
            shape = {"type": "box", "size": [float(v) for v in rng.uniform(0.03, 0.15, 2)] +
                     [float(rng.uniform(0.05, 0.3))], "yaw": float(rng.uniform(-math.pi, math.pi))}
        objects.append({"id": f"o{i}", "label": "thing", "position": position, "shape": shape})
    return objects


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request, tmp_path_factory):
    if request.param == "toy":
        path = tmp_path_factory.mktemp("urdf") / "toy.urdf"
        path.write_text(TOY_URDF)
    else:
        path = JUSTIN
    tool = Tool(path)
    yield request.param, tool, Reference(path)
    tool.close()


def test_verdicts_pairs_and_distances_agree_with_coal(robot):
    name, tool, ref = robot
    info = tool.ask({"op": "info"})
    assert info["margin"] == MARGIN
    links = info["links"]
    assert set(links) == set(ref.link_geoms), "links with geometry differ from Pinocchio's"
    self_pairs = [tuple(p) for p in info["self_pairs"]]
    assert self_pairs, "no self pairs checked"
    rng = np.random.default_rng(20261213)
    limits = {v: ref.limits(v) for v in info["variables"]}
    compared = colliding = free = skipped = distances = 0
    worst, worst_pair = 0.0, None
    for _ in range(SAMPLES):
        # Half the samples over the full limits, half near the middle of the limits, where
        # free configurations are common.
        spread = 1.0 if rng.random() < 0.5 else 0.3
        q = {v: float((lo + hi) / 2 + spread * rng.uniform(-0.5, 0.5) * (hi - lo)) for v, (lo, hi) in limits.items()}
        objects = random_scene(rng)
        bodies = env_bodies(objects)
        ref.pose(q)
        theirs = {}
        for a in links:
            for b, body in bodies.items():
                theirs[(a, b)] = ref.link_body(a, body)
        for a, b in self_pairs:
            theirs[(a, b)] = ref.link_link(a, b)
        query = {"q": q, "objects": objects, "table": TABLE}
        ours = {(p["a"], p["b"]): p["distance"] for p in tool.ask({"op": "distances", **query})["pairs"]}
        assert set(ours) == set(theirs)
        for key, d in ours.items():
            if d > 0.0 and theirs[key] > 0.0:
                err = abs(d - theirs[key])
                if err > worst:
                    worst, worst_pair = err, key
                assert err < DISTANCE_TOLERANCE, f"{name} {key}: ours {d} coal {theirs[key]} at {q} {objects}"
                distances += 1
        if min(abs(d - MARGIN) for d in theirs.values()) < BOUNDARY:
            skipped += 1
            continue
        check = tool.ask({"op": "check", **query})
        expected = {k for k, d in theirs.items() if d < MARGIN}
        assert check["free"] == (not expected), f"{name}: verdict differs at {q}: coal {sorted(expected)}"
        assert {(p["a"], p["b"]) for p in check["pairs"]} == expected
        compared += 1
        if expected:
            colliding += 1
        else:
            free += 1
    print(f"{name}: compared {compared}, colliding {colliding}, free {free}, skipped {skipped}, "
          f"distances {distances}, worst distance error {worst:.2e} ({worst_pair})")
    assert compared >= 0.95 * SAMPLES
    assert colliding >= 0.1 * compared and free >= 0.1 * compared, (colliding, free)


def test_allowed_hand_contact_is_exempt_and_nothing_else(robot):
    name, tool, ref = robot
    info = tool.ask({"op": "info"})
    hand = next(link for link in info["links"] if link.endswith("_hand"))
    q = {v: 0.0 for v in info["variables"]}
    ref.pose(q)
    i = ref.link_geoms[hand][0]
    centre = ref.gdata.oMg[i].translation
    target = {"id": "target", "label": "cup", "position": [float(centre[0]), float(centre[1]), float(centre[2]) - 0.02],
              "shape": {"type": "cylinder", "radius": 0.02, "height": 0.04}}
    base = {"op": "check", "q": q, "objects": [target], "table": None}
    hit = tool.ask(base)
    assert [hand, "target"] in [[p["a"], p["b"]] for p in hit["pairs"]]
    allowed = tool.ask({**base, "allow": [[hand, "target"]]})
    assert [hand, "target"] not in [[p["a"], p["b"]] for p in allowed["pairs"]]
    others = [[p["a"], p["b"]] for p in hit["pairs"] if [p["a"], p["b"]] != [hand, "target"]]
    assert [[p["a"], p["b"]] for p in allowed["pairs"]] == others
    assert allowed["free"] == (not others)


def test_malformed_lines_get_an_error_and_the_tool_goes_on(robot):
    _, tool, _ = robot
    assert "error" in tool.ask({"op": "teleport"})
    tool.proc.stdin.write("{not json\n")
    tool.proc.stdin.flush()
    assert "error" in json.loads(tool.proc.stdout.readline())
    assert "error" in tool.ask({"op": "check", "objects": [{"id": "a", "label": "x", "position": [0, 0, 0],
                                                           "shape": {"type": "cylinder", "radius": -1, "height": 1}}]})
    assert tool.ask({"op": "info"})["margin"] == MARGIN
