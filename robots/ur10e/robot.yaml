# Universal Robots UR10e (e-series) for seamplan.
# The URDF next to this file (ur10e.urdf) is GENERATED from it: python -m pipeline.urdfgen --write robots/ur10e/robot.yaml
# Frames = official ROS 2 ur_description: base_link (world, mounting plate) -> base (Rz(pi), DH/IK frame);
# link frames shoulder_link ... wrist_3_link as in ur_description; tool0 at the flange, z out of the flange.
units: {length: m, angle: rad, time: s}   # SI only; mass in kg, effort in N m, rate in Hz

name: ur10e
description: Universal Robots UR10e (e-series), 12.5 kg payload, 1300 mm reach

# Standard DH (base -> tool0), public UR values (ur_description default_kinematics / UR support site).
dh: {d1: 0.1807, a2: -0.6127, a3: -0.57155, d4: 0.17415, d5: 0.11985, d6: 0.11655}

joints:
  names: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
  # position limits: ur_description joint_limits.yaml: +-2pi, elbow +-pi  [rad]
  lower: [-6.283185307179586, -6.283185307179586, -3.141592653589793, -6.283185307179586, -6.283185307179586, -6.283185307179586]
  upper: [6.283185307179586, 6.283185307179586, 3.141592653589793, 6.283185307179586, 6.283185307179586, 6.283185307179586]
  # velocity: ur_description joint_limits.yaml for ur10e = radians(120) = 2/3 pi for base and shoulder,
  # radians(180) = pi for elbow and wrists (UR10e datasheet: 120, 120, 180, 180, 180, 180 deg/s)  [rad/s]
  velocity: [2.0943951023931953, 2.0943951023931953, 3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793]
  # acceleration / jerk: UR publishes no joint acceleration or jerk limit (joint_limits.yaml has
  # has_acceleration_limits: false). Chosen conservatively: 6 rad/s^2 (large joints; heavier arm than
  # the UR5e) / 8 rad/s^2 (wrists) and 150 / 200 rad/s^3, below cuRobo's UR10e defaults
  # (12-15 rad/s^2, 500 rad/s^3, NVlabs/curobo ur10e.yml).
  acceleration: [6.0, 6.0, 6.0, 8.0, 8.0, 8.0]   # [rad/s^2]
  jerk: [150.0, 150.0, 150.0, 200.0, 200.0, 200.0]   # [rad/s^3]
  effort: [330.0, 330.0, 150.0, 56.0, 56.0, 56.0]   # [N m], ur_description; URDF only

controller_rate: 500.0   # [Hz], e-series real-time interface

# Upper arm vertical, forearm horizontal, wrist 2 axis vertical, tool0 z pointing down [rad].
home: [0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, -1.5707963267948966, 0.0]

# Link masses [kg] (ur_description physical_parameters.yaml, rounded); inertials in the URDF are approximate.
masses: {base_link: 4.0, shoulder_link: 7.369, upper_arm_link: 13.051, forearm_link: 3.989, wrist_1_link: 2.1, wrist_2_link: 1.98, wrist_3_link: 0.615}

# Collision primitives per link, in that link's URDF frame [m]. capsule = points within `radius` of the
# segment p0-p1; cylinder = flat-ended cylinder around p0-p1. Radii: public UR10e drawings (base plate
# D190) and the cuRobo sphere model, plus 2-3 mm; not CAD-exact.
# Offsets along the joint-2/3/4 axes (local z of upper_arm_link/forearm_link/wrist_1_link): upper arm
# tube at z = 0.176 (ur_e_description shoulder_offset), forearm tube at z = 0.176 - 0.137 = 0.039.
collision:
  base_link:
    - {name: base, type: cylinder, radius: 0.098, p0: [0.0, 0.0, 0.0], p1: [0.0, 0.0, 0.1807]}
  shoulder_link:   # joint-2 housing; joint-2 axis is -y of shoulder_link, the upper arm sits at -0.176
    - {name: housing, type: capsule, radius: 0.092, p0: [0.0, 0.0, 0.0], p1: [0.0, -0.176, 0.0]}
  upper_arm_link:  # tube from the shoulder axis to the elbow axis (x = a2)
    - {name: tube, type: capsule, radius: 0.074, p0: [0.0, 0.0, 0.176], p1: [-0.6127, 0.0, 0.176]}
  forearm_link:
    - {name: elbow, type: capsule, radius: 0.085, p0: [0.0, 0.0, 0.039], p1: [0.0, 0.0, 0.176]}
    - {name: tube, type: capsule, radius: 0.060, p0: [0.0, 0.0, 0.039], p1: [-0.57155, 0.0, 0.039]}
  wrist_1_link:    # joint-4 housing along its axis, from the forearm tube plane (z = 0.039 - d4)
    - {name: housing, type: capsule, radius: 0.060, p0: [0.0, 0.0, -0.13515], p1: [0.0, 0.0, 0.0]}
  wrist_2_link:    # joint-5 housing from the joint-4 axis (z = -d5) to the joint-6 axis (origin)
    - {name: housing, type: capsule, radius: 0.060, p0: [0.0, 0.0, -0.11985], p1: [0.0, 0.0, 0.0]}
  wrist_3_link:    # joint-6 housing from the joint-5 axis (z = -d6) to the flange; cap bulges r/2 past it
    - {name: housing, type: capsule, radius: 0.052, p0: [0.0, 0.0, -0.11655], p1: [0.0, 0.0, -0.026]}

# Link pairs never checked for self-collision.
disabled_collision_pairs:
  # adjacent links: their primitives overlap at the joint by construction
  - [base_link, shoulder_link]
  - [shoulder_link, upper_arm_link]
  - [upper_arm_link, forearm_link]
  - [forearm_link, wrist_1_link]
  - [wrist_1_link, wrist_2_link]
  - [wrist_2_link, wrist_3_link]
  # provably never colliding (geometry above; checked by sampling in tests/test_collision.py):
  # upper arm tube lies within r=0.074 of the plane 0.176 from the base axis; base radius 0.098
  # (0.098 + 0.074 < 0.176)
  - [base_link, upper_arm_link]
  # wrist_2 stays within 0.060 of the plane at d4 = 0.17415 along the elbow axis, the forearm tube
  # within 0.060 of 0.039 (0.039 + 0.060 + 0.060 < 0.17415); the elbow housing is |a3| away
  - [forearm_link, wrist_2_link]
  # wrist_1 and wrist_3 stay within their radii of two parallel planes d5 = 0.11985 apart (0.060 + 0.052 < d5)
  - [wrist_1_link, wrist_3_link]
