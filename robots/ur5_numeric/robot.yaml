# Universal Robots UR5 (CB3) through the NUMERIC kinematics family: the same arm as robots/ur5, but
# its IK is multi-start + tracking on the chain of ur5.urdf (pipeline/robot/numeric.py) instead of the
# UR closed form. An example of `kinematics: {type: numeric, urdf: ...}` for arms no closed form covers,
# and the test that the numeric family finds the closed form's configurations and reconfigurations.
# The URDF next to this file (ur5_numeric.urdf) is GENERATED from it: python -m pipeline.robot.urdf --write robots/ur5_numeric/robot.yaml
# Frames: those of ../ur5/ur5.urdf (ur_description); the IK frame is base_link itself.
units: {length: m, angle: rad, time: s}   # SI only; mass in kg, effort in N m, rate in Hz

name: ur5_numeric
description: UR5 (CB3), numeric IK from its URDF (example of kinematics type numeric)

# The kinematic chain base_link -> tool0 of this URDF (joint origins and axes; 32 seeds per pose).
kinematics: {type: numeric, urdf: ../ur5/ur5.urdf, seeds: 32}

joints:
  names: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
  # position limits: ur_description joint_limits.yaml: +-2pi, elbow +-pi  [rad]
  lower: [-6.283185307179586, -6.283185307179586, -3.141592653589793, -6.283185307179586, -6.283185307179586, -6.283185307179586]
  upper: [6.283185307179586, 6.283185307179586, 3.141592653589793, 6.283185307179586, 6.283185307179586, 6.283185307179586]
  # velocity: ur_description joint_limits.yaml for ur5 = radians(180) = pi on every joint  [rad/s]
  velocity: [3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793]
  # acceleration / jerk: UR publishes no joint acceleration or jerk limit (joint_limits.yaml has
  # has_acceleration_limits: false). Chosen conservatively for smooth welding motion: 8 rad/s^2 and
  # 200 rad/s^3, about half of cuRobo's UR5e defaults (15 rad/s^2, 500 rad/s^3, NVlabs/curobo ur5e.yml).
  acceleration: [8.0, 8.0, 8.0, 8.0, 8.0, 8.0]   # [rad/s^2]
  jerk: [200.0, 200.0, 200.0, 200.0, 200.0, 200.0]   # [rad/s^3]
  effort: [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]   # [N m], ur_description; URDF only

controller_rate: 125.0   # [Hz], CB3 real-time interface

# Parked high: shoulder lift -100°, elbow 60°, wrist 1 -50°, wrist 2 -90° (tool pointing down, the torch tip
# ~0.25 m above a part on the table in front of the robot) [rad].
home: [0.0, -1.74532925199433, 1.047197551196598, -0.872664625997165, -1.570796326794897, 0.0]

# Link masses [kg] (ur_description physical_parameters.yaml, rounded); inertials in the URDF are approximate.
masses: {base_link: 4.0, shoulder_link: 3.7, upper_arm_link: 8.393, forearm_link: 2.275, wrist_1_link: 1.219, wrist_2_link: 1.219, wrist_3_link: 0.1879}

# Collision primitives per link, in that link's URDF frame [m]. capsule = points within `radius` of the
# segment p0-p1; cylinder = flat-ended cylinder around p0-p1. Radii: public UR5 drawings (base plate
# D149) and the cuRobo sphere model, plus 2-3 mm; not CAD-exact.
# Offsets along the joint-2/3/4 axes (local z of upper_arm_link/forearm_link/wrist_1_link): upper arm
# tube at z = 0.13585 (ur_description shoulder_offset), forearm tube at z = 0.13585 - 0.1197 = 0.01615.
collision:
  base_link:
    - {name: base, type: cylinder, radius: 0.077, p0: [0.0, 0.0, 0.0], p1: [0.0, 0.0, 0.089159]}
  shoulder_link:   # joint-2 housing; joint-2 axis is -y of shoulder_link, the upper arm sits at -0.13585
    - {name: housing, type: capsule, radius: 0.062, p0: [0.0, 0.0, 0.0], p1: [0.0, -0.13585, 0.0]}
  upper_arm_link:  # tube from the shoulder axis to the elbow axis (x = a2)
    - {name: tube, type: capsule, radius: 0.056, p0: [0.0, 0.0, 0.13585], p1: [-0.425, 0.0, 0.13585]}
  forearm_link:
    - {name: elbow, type: capsule, radius: 0.060, p0: [0.0, 0.0, 0.01615], p1: [0.0, 0.0, 0.13585]}
    - {name: tube, type: capsule, radius: 0.046, p0: [0.0, 0.0, 0.01615], p1: [-0.39225, 0.0, 0.01615]}
  wrist_1_link:    # joint-4 housing along its axis, from the forearm tube plane (z = 0.01615 - d4)
    - {name: housing, type: capsule, radius: 0.045, p0: [0.0, 0.0, -0.093], p1: [0.0, 0.0, 0.0]}
  wrist_2_link:    # joint-5 housing from the joint-4 axis (z = -d5) to the joint-6 axis (origin)
    - {name: housing, type: capsule, radius: 0.045, p0: [0.0, 0.0, -0.09465], p1: [0.0, 0.0, 0.0]}
  wrist_3_link:    # joint-6 housing from the joint-5 axis (z = -d6) to the flange; cap bulges r/2 past it
    - {name: housing, type: capsule, radius: 0.040, p0: [0.0, 0.0, -0.0823], p1: [0.0, 0.0, -0.020]}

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
  # upper arm tube lies within r=0.056 of the plane 0.13585 from the base axis; base radius 0.077
  # (0.077 + 0.056 < 0.13585)
  - [base_link, upper_arm_link]
  # wrist_2 stays within 0.045 of the plane at d4 = 0.10915 along the elbow axis, the forearm tube
  # within 0.046 of 0.01615 (0.01615 + 0.046 + 0.045 < 0.10915); the elbow housing is |a3| away
  - [forearm_link, wrist_2_link]
  # wrist_1 and wrist_3 stay within their radii of two parallel planes d5 = 0.09465 apart (0.045 + 0.040 < d5)
  - [wrist_1_link, wrist_3_link]
