<?xml version="1.0"?>
<!--
  clearway's Justin-like two-arm robot: a 3-DOF torso (plus one passively coupled joint)
  carrying two 7-DOF arms, mounted at a table. Written from the public numbers of robot.md.

  Frames
  - `world` is the table top (method.md's frame; origin on the torso yaw axis, x forward,
    z up). `base_plate` is 1.00 m below it (fixed joint `world_to_base_plate`).
  - `torso_base` is TransZ(0.5884) above the base plate (fixed joint `torso_base_joint`).

  DH convention (Craig's modified DH). Each row [d, theta, a, alpha] of robot.md is a joint
  transform T = RotX(alpha) * TransX(a) * RotZ(theta + q) * TransZ(d). Because TransZ(d)
  commutes with RotZ(q), T = [RotX(alpha) TransX(a) RotZ(theta) TransZ(d)] * RotZ(q), so every
  revolute joint here has
    origin xyz = (a, -d sin(alpha), d cos(alpha)),  origin rpy = rpy(RotX(alpha) RotZ(theta)),
    axis = (0 0 1),
  and the child link's frame is exactly DH frame i. rpy is URDF's fixed-axis roll-pitch-yaw,
  R = Rz(yaw) Ry(pitch) Rx(roll); the values are written to full double precision.

  Torso: torso_joint1 (yaw) [0.1055, 0, 0, 0], torso_joint2 (pitch) [0, -pi/2, 0, -pi/2],
  torso_joint3 (pitch) [0, 0, 0.3, 0] and the passive joint 4 [0, 0, 0.3, 0] with
  q4 = -q2 - q3, which keeps the chest upright. URDF has no "sum" mimic, so joint 4 is two
  coincident revolute joints about the same axis: `torso_joint4a` (origin TransX(0.3), mimics
  torso_joint2 with multiplier -1) and `torso_joint4b` (identity origin, mimics torso_joint3
  with multiplier -1). Their composition is RotX(0) TransX(0.3) RotZ(-q2 - q3).

  Arm mounts: fixed joints from `torso_link4` (the frame after joint 4) with robot.md's
  homogeneous matrices, with cos 30 deg written exactly. With every joint at 0 the shoulder
  centres are at (0.088, -0.256, 1.4839) (right) and (0.088, +0.256, 1.4839) (left) above the
  base plate, i.e. 0.4839 m above the table top.

  Arm links: `<side>_arm_link<i>` is DH frame i of robot.md's arm tables. The shoulder centre
  is the origin of link 1..2, the elbow the origin of link 3..4 (0.40 m from the shoulder),
  the wrist the origin of link 5..7 (0.39 m from the elbow; joints 6 and 7 intersect there).

  Hand and TCP. `<side>_hand` is rigid with link 7 (identity fixed joint) and is the last link
  before the TCP, so that a collision checker can allow "hand touches target" on its own.
  robot.md's TCP is 0.118 m past the wrist, rotation [[-1,0,0],[0,0,1],[0,1,0]] in link 7
  (its z axis, link 7's y axis, points out of the hand). The project then turns the TCP
  frame about its own z axis by gamma:
      T_tcp = T_robot.md * RotZ(gamma),  right: gamma = 90 deg,  left: gamma = -90 deg.
  Why: method.md's grasp convention puts TCP z = the approach direction (horizontal, into the
  object) and TCP x = world up. With gamma = +90 deg (right), a side grasp in front of the
  chest is reached with the elbow down, wrist joints 5 and 6 at about 0 and joint 7 near the
  middle of its range (with the elbow hanging, about [-14, -120, -4, 102, 0, 0, 28] deg for an object at
  (0.55, -0.2) approached from 45 deg right-front): the side grasp a person makes with the
  thumb up. gamma was picked in 15 deg steps as the turn whose side grasps (four objects over
  the table) have IK solutions with the wrist closest to the middle of its ranges; the
  reachable fraction of method.md's grasp poses over the table grid barely depends on it
  (0.68 to 0.74 over all turns; 0.73 at +90 deg; see daemon/tests/kinematics_reach.rs).
  The left TCP (gamma = -90 deg) is the mirror image of the right one: equal joint values
  give postures mirrored in the x-z plane.

  Collision geometry (boxes, cylinders and spheres; no meshes, and urdfdom rejects
  <capsule>): torso column and the two torso segments r 0.14, chest r 0.14, shoulder housings
  sphere r 0.12, upper arm cylinder r 0.09 over 0.40 m with a sphere r 0.09 at the elbow.
  The forearm is a cylinder r 0.075 from the elbow to 0.08 m short of the wrist centre
  (0.31 m long): the LWR forearm tapers towards its pitch-pitch wrist, and stopping short
  lets the forearm come down at an angle onto a hand held level. The wrist is a sphere
  r 0.04 at the wrist centre (the flange housing of joints 6 and 7).
  The hand is shaped for method.md's side grasp: the approach (TCP z) is horizontal and
  TCP x points up, so the fingers close horizontally around an upright object and the hand's
  vertical extent is only the palm and finger stack, a few cm either side of the grasp axis.
  It is one box, in the hand frame (TCP z = hand y, TCP x = hand z, TCP y = hand x, on both
  sides): 0.11 m across the fingers (hand x, half-width 0.055), 0.06 m high (hand z,
  half-height 0.03), along the approach from the wrist flange 0.04 m past the wrist centre to
  0.03 m beyond the TCP (hand y 0.04..0.148). With the TCP 0.02 m off the object's surface
  (method.md's standoff) the finger tips reach 0.01 m past that surface, wrapping the front of
  the object - a grasp in which the hand touches the target, as method.md allows. At the
  lowest grasp height of the fixtures (0.05 m, an object 0.10 m high) the hand's underside is
  0.02 m and the wrist's 0.01 m above the table top.
-->
<robot name="justin">
  <link name="world"/>
  <link name="base_plate"/>
  <joint name="world_to_base_plate" type="fixed">
    <parent link="world"/><child link="base_plate"/>
    <origin xyz="0.0 0.0 -1.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="torso_base">
    <collision>
      <origin xyz="0.0 0.0 -0.24145000000000005" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.14" length="0.6939"/></geometry>
    </collision>
  </link>
  <joint name="torso_base_joint" type="fixed">
    <parent link="base_plate"/><child link="torso_base"/>
    <origin xyz="0.0 0.0 0.5884" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="torso_link1"/>
  <joint name="torso_joint1" type="revolute">
    <parent link="torso_base"/><child link="torso_link1"/>
    <origin xyz="0.0 0.0 0.1055" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="100" velocity="1.5"/>
  </joint>
  <link name="torso_link2">
    <collision>
      <origin xyz="0.15 0.0 0.0" rpy="0.0 1.5707963267948966 0.0"/>
      <geometry><cylinder radius="0.14" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="torso_joint2" type="revolute">
    <parent link="torso_link1"/><child link="torso_link2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -1.5707963267948966 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="100" velocity="1.5"/>
  </joint>
  <link name="torso_link3">
    <collision>
      <origin xyz="0.15 0.0 0.0" rpy="0.0 1.5707963267948966 0.0"/>
      <geometry><cylinder radius="0.14" length="0.3"/></geometry>
    </collision>
  </link>
  <joint name="torso_joint3" type="revolute">
    <parent link="torso_link2"/><child link="torso_link3"/>
    <origin xyz="0.3 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="2.356194490192345" effort="100" velocity="1.5"/>
  </joint>
  <link name="torso_link4a"/>
  <joint name="torso_joint4a" type="revolute">
    <parent link="torso_link3"/><child link="torso_link4a"/>
    <origin xyz="0.3 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.356194490192345" upper="2.356194490192345" effort="100" velocity="1.5"/>
    <mimic joint="torso_joint2" multiplier="-1" offset="0"/>
  </joint>
  <link name="torso_link4">
    <collision>
      <origin xyz="0.095 0.0 0.0" rpy="0.0 1.5707963267948966 0.0"/>
      <geometry><cylinder radius="0.14" length="0.19"/></geometry>
    </collision>
  </link>
  <joint name="torso_joint4b" type="revolute">
    <parent link="torso_link4a"/><child link="torso_link4"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.356194490192345" upper="2.356194490192345" effort="100" velocity="1.5"/>
    <mimic joint="torso_joint3" multiplier="-1" offset="0"/>
  </joint>
  <link name="right_arm_mount">
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.12"/></geometry>
    </collision>
  </link>
  <joint name="right_arm_mount_joint" type="fixed">
    <parent link="torso_link4"/><child link="right_arm_mount"/>
    <origin xyz="0.19 0.088 -0.256" rpy="3.141592653589793 0.5235987755982989 3.141592653589793"/>
  </joint>
  <link name="right_arm_link1"/>
  <joint name="right_arm_joint1" type="revolute">
    <parent link="right_arm_mount"/><child link="right_arm_link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.9"/>
  </joint>
  <link name="right_arm_link2"/>
  <joint name="right_arm_joint2" type="revolute">
    <parent link="right_arm_link1"/><child link="right_arm_link2"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.9"/>
  </joint>
  <link name="right_arm_link3">
    <collision>
      <origin xyz="0.0 0.0 -0.2" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.09" length="0.4"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.09"/></geometry>
    </collision>
  </link>
  <joint name="right_arm_joint3" type="revolute">
    <parent link="right_arm_link2"/><child link="right_arm_link3"/>
    <origin xyz="0.0 0.4 0.0" rpy="0.0 -1.5707963267948966 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="1.9"/>
  </joint>
  <link name="right_arm_link4"/>
  <joint name="right_arm_joint4" type="revolute">
    <parent link="right_arm_link3"/><child link="right_arm_link4"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="100" velocity="1.9"/>
  </joint>
  <link name="right_arm_link5">
    <collision>
      <origin xyz="0.0 0.0 -0.235" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.075" length="0.31"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="right_arm_joint5" type="revolute">
    <parent link="right_arm_link4"/><child link="right_arm_link5"/>
    <origin xyz="0.0 0.39 0.0" rpy="1.5707963267948966 0.0 -3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="1.9"/>
  </joint>
  <link name="right_arm_link6"/>
  <joint name="right_arm_joint6" type="revolute">
    <parent link="right_arm_link5"/><child link="right_arm_link6"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -1.5707963267948966 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7871434926494426" upper="1.3962634015954636" effort="100" velocity="1.9"/>
  </joint>
  <link name="right_arm_link7"/>
  <joint name="right_arm_joint7" type="revolute">
    <parent link="right_arm_link6"/><child link="right_arm_link7"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 1.5707963267948966 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="2.356194490192345" effort="100" velocity="1.9"/>
  </joint>
  <link name="right_hand">
    <collision>
      <origin xyz="0.0 0.094 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.11 0.108 0.06"/></geometry>
    </collision>
  </link>
  <joint name="right_hand_joint" type="fixed">
    <parent link="right_arm_link7"/><child link="right_hand"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="right_tcp"/>
  <joint name="right_tcp_joint" type="fixed">
    <parent link="right_hand"/><child link="right_tcp"/>
    <origin xyz="0.0 0.118 0.0" rpy="0.0 -1.5707963267948966 -1.5707963267948966"/>
  </joint>
  <link name="left_arm_mount">
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.12"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_mount_joint" type="fixed">
    <parent link="torso_link4"/><child link="left_arm_mount"/>
    <origin xyz="0.19 0.088 0.256" rpy="0.0 0.5235987755982989 0.0"/>
  </joint>
  <link name="left_arm_link1"/>
  <joint name="left_arm_joint1" type="revolute">
    <parent link="left_arm_mount"/><child link="left_arm_link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="3.141592653589793 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.9"/>
  </joint>
  <link name="left_arm_link2"/>
  <joint name="left_arm_joint2" type="revolute">
    <parent link="left_arm_link1"/><child link="left_arm_link2"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.9"/>
  </joint>
  <link name="left_arm_link3">
    <collision>
      <origin xyz="0.0 0.0 0.2" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.09" length="0.4"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.09"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_joint3" type="revolute">
    <parent link="left_arm_link2"/><child link="left_arm_link3"/>
    <origin xyz="0.0 -0.4 0.0" rpy="0.0 -1.5707963267948966 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="1.9"/>
  </joint>
  <link name="left_arm_link4"/>
  <joint name="left_arm_joint4" type="revolute">
    <parent link="left_arm_link3"/><child link="left_arm_link4"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="100" velocity="1.9"/>
  </joint>
  <link name="left_arm_link5">
    <collision>
      <origin xyz="0.0 0.0 0.235" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.075" length="0.31"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="left_arm_joint5" type="revolute">
    <parent link="left_arm_link4"/><child link="left_arm_link5"/>
    <origin xyz="0.0 -0.39 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="1.9"/>
  </joint>
  <link name="left_arm_link6"/>
  <joint name="left_arm_joint6" type="revolute">
    <parent link="left_arm_link5"/><child link="left_arm_link6"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 1.5707963267948966 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7871434926494426" upper="1.3962634015954636" effort="100" velocity="1.9"/>
  </joint>
  <link name="left_arm_link7"/>
  <joint name="left_arm_joint7" type="revolute">
    <parent link="left_arm_link6"/><child link="left_arm_link7"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -1.5707963267948966 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="2.356194490192345" effort="100" velocity="1.9"/>
  </joint>
  <link name="left_hand">
    <collision>
      <origin xyz="0.0 0.094 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.11 0.108 0.06"/></geometry>
    </collision>
  </link>
  <joint name="left_hand_joint" type="fixed">
    <parent link="left_arm_link7"/><child link="left_hand"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="left_tcp"/>
  <joint name="left_tcp_joint" type="fixed">
    <parent link="left_hand"/><child link="left_tcp"/>
    <origin xyz="0.0 0.118 0.0" rpy="0.0 1.5707963267948966 1.5707963267948966"/>
  </joint>
</robot>
