"""Our IK (`clearwayd kinematics`, release build) against TRAC-IK (PyPI pytracik) on the same targets.

Targets: FK (Pinocchio) of random in-limit configurations of Justin's right arm with the torso at
0; seeds: the arm's limit midpoints. Our time per solve is the tool's own measurement
(`time_us`, the solve alone); TRAC-IK's is measured around each `pytracik.ik` call. TRAC-IK ignores
mimic joints, so its chain starts at the chest (`torso_link4`) with the targets moved into that
frame: the torso locked at 0. Every solution of either solver is verified with Pinocchio's FK
(0.1 mm, 1 mrad, within limits). TRAC-IK runs with its usual settings (Speed, eps 1e-5,
timeout 5 ms).

Usage: python tests/bench/ik_compare.py [--targets N] [--bin PATH]. The binary defaults to
$CLEARWAYD_BIN, else $CARGO_TARGET_DIR/release/clearwayd, else target/release/clearwayd (build it
with `cargo build --release --bin clearwayd`). Prints a table, then one JSON line.
"""

import argparse
import json
import os
import pathlib
import subprocess
import time

import numpy as np
import pinocchio as pin
import pytracik

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = ROOT / "config" / "robots" / "justin.urdf"
ARM = [f"right_arm_joint{i}" for i in range(1, 8)]
POS_TOL, ROT_TOL = 1e-4, 1e-3


def default_bin():
    if os.environ.get("CLEARWAYD_BIN"):
        return os.environ["CLEARWAYD_BIN"]
    target = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
    return str(pathlib.Path(target) / "release" / "clearwayd")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=2000)
    parser.add_argument("--bin", default=default_bin())
    args = parser.parse_args()

    model = pin.buildModelFromUrdf(str(URDF))
    data = model.createData()
    tcp = model.getFrameId("right_tcp")
    chest = model.getFrameId("torso_link4")
    index = {name: model.joints[model.getJointId(name)].idx_q for name in ARM}
    lower = np.array([model.lowerPositionLimit[index[n]] for n in ARM])
    upper = np.array([model.upperPositionLimit[index[n]] for n in ARM])
    mid = 0.5 * (lower + upper)

    def fk(values):
        q = pin.neutral(model)
        for n, v in zip(ARM, values):
            q[index[n]] = v
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[tcp].copy(), data.oMf[chest].copy()

    def verified(values, target):
        values = np.asarray(values, dtype=np.float64)
        if np.any(values < lower - 1e-9) or np.any(values > upper + 1e-9):
            return False
        reached, _ = fk(values)
        return (np.linalg.norm(reached.translation - target.translation) < POS_TOL
                and np.linalg.norm(pin.log3(reached.rotation.T @ target.rotation)) < ROT_TOL)

    rng = np.random.default_rng(2006)
    targets = [fk(rng.uniform(lower, upper))[0] for _ in range(args.targets)]
    chest_pose = fk(mid)[1]

    # Ours, through the tool.
    seed = {n: float(v) for n, v in zip(ARM, mid)}
    requests = []
    for i, t in enumerate(targets):
        quat = pin.Quaternion(t.rotation)
        requests.append(json.dumps({"op": "ik", "chain": "right", "seed": seed, "rng_seed": i, "target": {
            "position": t.translation.tolist(), "quaternion": [quat.x, quat.y, quat.z, quat.w]}}))
    out = subprocess.run([args.bin, "kinematics"], input="\n".join(requests) + "\n",
                         capture_output=True, text=True, check=True)
    answers = [json.loads(line) for line in out.stdout.splitlines()]
    ours_ok, ours_us = 0, []
    for t, a in zip(targets, answers):
        ours_us.append(a["time_us"])
        if a["solved"] and verified([a["q"][n] for n in ARM], t):
            ours_ok += 1

    # TRAC-IK, chest -> right_tcp (the torso locked at 0).
    solver = pytracik.TRAC_IK("torso_link4", "right_tcp", URDF.read_text(), 0.005, 1e-5, pytracik.Speed)
    assert pytracik.get_num_joints(solver) == 7
    tr_seed = np.array(mid, dtype=np.float64)
    tr_ok, tr_us = 0, []
    for t in targets:
        local = chest_pose.actInv(t)
        quat = pin.Quaternion(local.rotation)
        position = [float(v) for v in local.translation]
        start = time.perf_counter()
        result = pytracik.ik(solver, tr_seed, *position, float(quat.x), float(quat.y), float(quat.z), float(quat.w))
        tr_us.append((time.perf_counter() - start) * 1e6)
        if result[0] >= 0 and verified(result[1:], t):
            tr_ok += 1

    n = len(targets)
    rows = [("clearway IK", ours_ok / n, np.median(ours_us), np.percentile(ours_us, 99)),
            ("TRAC-IK", tr_ok / n, np.median(tr_us), np.percentile(tr_us, 99))]
    print(f"{n} random reachable targets, Justin right arm, torso locked, seeds at the limit midpoints")
    print(f"{'solver':<14}{'solve rate':>12}{'median us':>12}{'p99 us':>12}")
    for name, rate, med, p99 in rows:
        print(f"{name:<14}{rate:>11.2%} {med:>11.1f} {p99:>11.1f}")
    print(json.dumps({"targets": n, "solve_rate": ours_ok / n, "median_us": float(np.median(ours_us)),
                      "p99_us": float(np.percentile(ours_us, 99)), "tracik_solve_rate": tr_ok / n,
                      "tracik_median_us": float(np.median(tr_us)), "tracik_p99_us": float(np.percentile(tr_us, 99))}))


if __name__ == "__main__":
    main()
