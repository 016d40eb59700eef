"""IK of `clearwayd kinematics` on 10 000 random reachable targets per chain, verified by Pinocchio.

Targets are Pinocchio's FK of random in-limit configurations of the chain (other joints at 0,
the torso locked at 0); seeds are the chain's limit midpoints. Every solution must reach its
target within 0.1 mm and 1 mrad by Pinocchio's FK and lie within the joint limits; at least
99.9 % of the targets must be solved. Chains: both arms of justin.urdf, and Baxter's left arm
(example-robot-data's baxter.urdf, `base` -> `left_gripper`, joints s0..w2).
"""

import pathlib
import sysconfig

import numpy as np
import pinocchio as pin
from conftest import run_tool_lines
import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
JUSTIN = ROOT / "config" / "robots" / "justin.urdf"
BAXTER = (
    pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots" / "baxter_description" / "urdf" / "baxter.urdf"
)
TARGETS = 10_000


def run_lines(args, requests):
    """Sends JSON requests to `clearwayd kinematics ARGS` and returns the parsed answers."""
    return run_tool_lines("kinematics", args, requests)


CASES = [
    pytest.param(JUSTIN, [], "right", "right_tcp", id="justin-right"),
    pytest.param(JUSTIN, [], "left", "left_tcp", id="justin-left"),
    pytest.param(BAXTER, ["--base", "base", "--tip", "left_gripper"], "main", "left_gripper", id="baxter-left"),
]


@pytest.mark.parametrize("urdf,args,chain,tip", CASES)
def test_ik_solves_random_reachable_targets(urdf, args, chain, tip):
    args = (["--urdf", str(urdf)] if urdf != JUSTIN else []) + args
    info = run_lines(args, [{"op": "info"}])[0]
    names = info["chains"][chain]["variables"]
    assert len(names) == 7
    limits = {v["name"]: (v["lower"], v["upper"]) for v in info["variables"]}
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId(tip)

    def configuration(values):
        q = pin.neutral(model)
        for name, value in values.items():
            joint = model.joints[model.getJointId(name)]
            q[joint.idx_q] = value
        return q

    def tip_pose(values):
        pin.framesForwardKinematics(model, data, configuration(values))
        return data.oMf[frame].copy()

    rng = np.random.default_rng(7)
    seed = {n: 0.5 * (limits[n][0] + limits[n][1]) for n in names}
    requests, targets = [], []
    for i in range(TARGETS):
        values = {n: float(rng.uniform(*limits[n])) for n in names}
        pose = tip_pose(values)
        quat = pin.Quaternion(pose.rotation)
        targets.append(pose)
        requests.append({
            "op": "ik", "chain": chain, "seed": seed, "rng_seed": i,
            "target": {"position": pose.translation.tolist(), "quaternion": [quat.x, quat.y, quat.z, quat.w]},
        })
    answers = run_lines(args, requests)
    solved = 0
    for target, answer in zip(targets, answers):
        assert answer["ok"], answer
        if not answer["solved"]:
            continue
        solved += 1
        q = answer["q"]
        for n in names:
            assert limits[n][0] <= q[n] <= limits[n][1], (n, q[n])
        for n, value in q.items():
            if n not in names:
                assert value == 0.0, f"{n} is not in the chain but moved"
        reached = tip_pose({n: q[n] for n in names})
        error = reached.actInv(target)
        assert np.linalg.norm(reached.translation - target.translation) < 1e-4
        assert np.linalg.norm(pin.log3(error.rotation)) < 1e-3
    rate = solved / TARGETS
    print(f"{chain} on {urdf.name}: solved {solved}/{TARGETS} = {rate:.4%}")
    assert rate >= 0.999, rate
