"""Forward kinematics of `clearwayd kinematics` against Pinocchio on config/robots/justin.urdf.

1000 random in-limit configurations; every link's pose must agree within 1e-9. Joints are
mapped by name (Pinocchio orders them by tree traversal). Pinocchio builds the URDF's mimic
joints (`torso_joint4a`, `torso_joint4b`) as ordinary joints here, so their values are set from
the mimic rule: q4a = -q2, q4b = -q3.
"""

import pathlib

import numpy as np
import pinocchio as pin
from conftest import run_tool_lines

ROOT = pathlib.Path(__file__).resolve().parent.parent
URDF = ROOT / "config" / "robots" / "justin.urdf"
MIMIC = {"torso_joint4a": ("torso_joint2", -1.0), "torso_joint4b": ("torso_joint3", -1.0)}


def run_lines(args, requests):
    """Sends JSON requests to `clearwayd kinematics ARGS` and returns the parsed answers."""
    return run_tool_lines("kinematics", args, requests)


def pin_configuration(model, values):
    """A Pinocchio configuration from joint values by name, mimic joints from their rule."""
    q = pin.neutral(model)
    for jid in range(1, model.njoints):
        name = model.names[jid]
        if name in MIMIC:
            leader, gain = MIMIC[name]
            value = gain * values[leader]
        else:
            value = values[name]
        q[model.joints[jid].idx_q] = value
    return q


def test_fk_matches_pinocchio():
    info = run_lines([], [{"op": "info"}])[0]
    variables = info["variables"]
    assert len(variables) == 17
    model = pin.buildModelFromUrdf(str(URDF))
    data = model.createData()
    rng = np.random.default_rng(20061009)
    configs = [{v["name"]: float(rng.uniform(v["lower"], v["upper"])) for v in variables} for _ in range(1000)]
    answers = run_lines([], [{"op": "fk", "q": c} for c in configs])
    worst = 0.0
    for values, answer in zip(configs, answers):
        assert answer["ok"], answer
        pin.framesForwardKinematics(model, data, pin_configuration(model, values))
        for link, pose in answer["links"].items():
            reference = data.oMf[model.getFrameId(link, pin.BODY)]
            x, y, z, w = pose["quaternion"]
            ours = pin.SE3(pin.Quaternion(w, x, y, z).matrix(), np.array(pose["position"]))
            worst = max(worst, np.abs(ours.homogeneous - reference.homogeneous).max())
    assert worst < 1e-9, worst
