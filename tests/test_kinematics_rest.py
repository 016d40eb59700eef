"""Justin's rest postures (RobotSpec::default, read through `clearwayd kinematics`' FK of the
same joint values) are free of collision, checked with coal on justin.urdf's own geometry:
each arm keeps at least 0.01 m (method.md's margin) from the torso, the other arm and the table
(top at z = 0, 0.05 m thick, front edge at x = 0.30).
"""

import pathlib

import coal
import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parent.parent
URDF = ROOT / "config" / "robots" / "justin.urdf"
# RobotSpec::default's rest posture (daemon/src/planner/robot_spec.rs, JUSTIN_RIGHT_REST); the
# left arm uses the same values, which mirror the right arm.
REST = [0.0, -1.9, 0.0, 0.25, 0.0, 0.0, 0.0]
MARGIN = 0.01


def test_rest_postures_are_collision_free():
    model = pin.buildModelFromUrdf(str(URDF))
    geometry = pin.buildGeomFromUrdf(model, str(URDF), pin.COLLISION)
    data, gdata = model.createData(), geometry.createData()
    q = pin.neutral(model)
    for side in ("right", "left"):
        for i, value in enumerate(REST):
            q[model.joints[model.getJointId(f"{side}_arm_joint{i + 1}")].idx_q] = value
    pin.updateGeometryPlacements(model, data, geometry, gdata, q)
    table = coal.Box(2.0, 3.0, 0.05)
    table_pose = coal.Transform3s(np.eye(3), np.array([1.30, 0.0, -0.025]))

    def placed(i):
        return coal.Transform3s(gdata.oMg[i].rotation, gdata.oMg[i].translation)

    def link(i):
        return model.frames[geometry.geometryObjects[i].parentFrame].name

    def is_arm(name, side):
        return name.startswith(f"{side}_arm_link") or name == f"{side}_hand"

    closest = {}
    for i, g in enumerate(geometry.geometryObjects):
        for side in ("right", "left"):
            if not is_arm(link(i), side):
                continue
            d = coal.distance(g.geometry, placed(i), table, table_pose, coal.DistanceRequest(), coal.DistanceResult())
            closest[(link(i), "table")] = d
            for j, h in enumerate(geometry.geometryObjects):
                other = link(j)
                if other.startswith(side):
                    continue  # own arm links: adjacent or far apart along the chain
                d = coal.distance(g.geometry, placed(i), h.geometry, placed(j), coal.DistanceRequest(), coal.DistanceResult())
                closest[(link(i), other)] = min(d, closest.get((link(i), other), np.inf))
    assert closest, "no arm geometry found"
    worst = min(closest, key=closest.get)
    assert closest[worst] > MARGIN, (worst, closest[worst])
    # Both wrists are below the table top and behind its front edge.
    pin.framesForwardKinematics(model, data, q)
    for side in ("right", "left"):
        p = data.oMf[model.getFrameId(f"{side}_arm_link5")].translation
        assert p[2] < -0.05 and p[0] < 0.30, p
