# KUKA KR 6 R700 sixx (KR AGILUS) for seamplan.
# Sources: kinematic chain, joint names, limits, collision meshes: ROS-Industrial github.com/ros-industrial/kuka_experimental@e78bbd15edb2b39c9053ff3b963ef2947e10a531:kuka_kr6_support/urdf/kr6r700sixx_macro.xacro
#   (copied in tests/data/rosi_chains.json); OPW parameters: github.com/ros-industrial/kuka_experimental@e78bbd15edb2b39c9053ff3b963ef2947e10a531:kuka_kr6_support/config/opw_kinematics_kr6r700sixx.yaml.
#   tests/test_opw_rosi.py checks opw_fk(kinematics) against that URDF chain (base_link -> tool0) at 600
#   random joint sets inside the limits, and these joint names/limits/OPW values against the ROS-I files.
# The URDF next to this file (kuka_kr6_r700.urdf) is GENERATED from it: python -m pipeline.robot.urdf --write robots/kuka_kr6_r700/robot.yaml
# Link frames of the generated URDF (aligned frames, as in ROS-I): at q = 0 every link frame is parallel to
# base_link; origins at q = 0 in base_link [m], from the OPW product at t = -offsets:
#   base_link  [0.0, 0.0, 0.0]   (base origin)
#   link_1     [0.0, 0.0, 0.0]
#   link_2     [0.025, 0.0, 0.4]
#   link_3     [0.34, 0.0, 0.4]
#   link_4     [0.705, 0.0, 0.435]
#   link_5     [0.705, 0.0, 0.435]
#   link_6     [0.705, 0.0, 0.435]
#   tool0      [0.785, 0.0, 0.435]   (c4 along the flange normal, rotation = OPW flange frame)
# URDF joint axes (sign_corrections x OPW axis at q = 0, in these frames; equal to the ROS-I axes): [0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]
units: {length: m, angle: rad, time: s}   # SI only; mass in kg, effort in N m, rate in Hz

name: kuka_kr6_r700
description: KUKA KR 6 R700 sixx, 6 kg payload, 706.7 mm reach

# OPW parameters [m] and joint convention t = q * sign_corrections - offsets, from kuka_kr6_support/config/opw_kinematics_kr6r700sixx.yaml
#   (file writes offsets as [0.0, -1.57079632679, 0, 0, 0, 0]; written here as exact radians).
kinematics: {type: opw, a1: 0.025, a2: -0.035, b: 0.0, c1: 0.4, c2: 0.315, c3: 0.365, c4: 0.08,
             offsets: [0.0, -1.5707963267948966, 0.0, 0.0, 0.0, 0.0], sign_corrections: [-1, 1, 1, -1, 1, -1]}
links: [base_link, link_1, link_2, link_3, link_4, link_5, link_6]   # ROS-I link names, root first
joints:
  names: [joint_a1, joint_a2, joint_a3, joint_a4, joint_a5, joint_a6]   # exactly the ROS-I joint names
  # position / velocity limits: the ROS-I xacro <limit> values, evaluated to radians (the vendor data sheet
  # was not re-checked here):
  #   joint_a1: lower="${radians(-170)}" upper="${radians(170)}" effort="0" velocity="${radians(360)}"
  #   joint_a2: lower="${radians(-190)}" upper="${radians(45)}" effort="0" velocity="${radians(300)}"
  #   joint_a3: lower="${radians(-120)}" upper="${radians(156)}" effort="0" velocity="${radians(360)}"
  #   joint_a4: lower="${radians(-185)}" upper="${radians(185)}" effort="0" velocity="${radians(381)}"
  #   joint_a5: lower="${radians(-120)}" upper="${radians(120)}" effort="0" velocity="${radians(388)}"
  #   joint_a6: lower="${radians(-350)}" upper="${radians(350)}" effort="0" velocity="${radians(615)}"
  lower: [-2.9670597283903604, -3.3161255787892263, -2.0943951023931953, -3.2288591161895095, -2.0943951023931953, -6.1086523819801535]   # [rad]
  upper: [2.9670597283903604, 0.7853981633974483, 2.722713633111154, 3.2288591161895095, 2.0943951023931953, 6.1086523819801535]   # [rad]
  velocity: [6.283185307179586, 5.235987755982989, 6.283185307179586, 6.649704450098396, 6.771877497737998, 10.733774899765127]   # [rad/s]
  # acceleration / jerk: the vendor publishes none (and the ROS-I URDF has none). Chosen conservatively for
  # smooth welding motion: acceleration = 2 x velocity (full speed in 0.5 s), jerk = 25 x acceleration
  # (acceleration ramp 40 ms); same ratios as the bundled UR5 (8 rad/s^2 at pi rad/s, 200 rad/s^3).
  acceleration: [12.566, 10.472, 12.566, 13.299, 13.544, 21.468]   # [rad/s^2]
  jerk: [314.2, 261.8, 314.2, 332.5, 338.6, 536.7]   # [rad/s^3]
  effort: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # [N m], URDF only; ROS-I xacro values verbatim (ROS-I gives effort="0": unknown)

controller_rate: 250.0   # [Hz] KUKA RSI, 4 ms cycle: ros-industrial/kuka_experimental kuka_rsi_hw_interface/krl/KR_C4/README.md ("The RSI interface operates at 250 Hz (4ms cycle)")

# Parked pose, torch (tool0 z) pointing straight down in front of the robot [rad]: OPW angles t1 = t4 = t6 at
# their q = 0 values, upper arm t2 = 0 deg forward of vertical, elbow t3 = 125 deg, t5 = 180 - t2 - t3 deg;
# opw_fk: tool0 at [0.344, 0.0, 0.454] m, z axis [0.0, 0.0, -1.0]; capsules below clear by >= 0.028 m
# (closest enabled pair base_link-link_2).
home: [0.0, -1.5707963267948966, 2.181661564992912, 0.0, 0.9599310885968813, 0.0]

# Link masses [kg]: APPROXIMATE. Total 50.0 kg = KUKA KR AGILUS sixx data sheet, approx. 50 kg (from memory, not re-checked here),
# split over the links in proportion to the volumes of the collision primitives below (at least 0.1 kg);
# not vendor data.
masses: {base_link: 16.3, link_1: 12.4, link_2: 14.6, link_3: 2.8, link_4: 3.3, link_5: 0.5, link_6: 0.1}

# Collision primitives per link, in that link's frame above [m]. capsule = points within `radius` of the segment
# p0-p1; cylinder = flat-ended cylinder around p0-p1. Each is fitted to the ROS-I collision mesh of the link
# (vertices + 4000 surface samples, trimesh), shifted from the ROS-I link frame into ours by the origin
# difference at q = 0 (both frames are aligned): axis = the best of x/y/z/principal axis by volume,
# centre line through the (approximate) minimum enclosing circle, radius = max distance + 5 mm,
# end points just covering every point. Not CAD-exact, a few mm generous.
collision:
  base_link:   # mesh kr6_agilus/collision/base_link.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; vertical cylinder from z = 0 (the base plate) up
    - {name: base, type: cylinder, radius: 0.189, p0: [-0.0568, 0.0, 0.0], p1: [-0.0568, 0.0, 0.2658]}
  link_1:   # mesh kr6_agilus/collision/link_1.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.4]
    - {name: body, type: capsule, radius: 0.153, p0: [0.0264, 0.0003, 0.2844], p1: [0.0264, 0.0003, 0.3918]}
  link_2:   # mesh kr6r700sixx/collision/link_2.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]
    - {name: body, type: capsule, radius: 0.137, p0: [0.0304, -0.0006, -0.0005], p1: [0.3041, -0.0006, -0.0005]}
  link_3:   # mesh kr6_agilus/collision/link_3.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]
    - {name: body, type: capsule, radius: 0.099, p0: [0.0386, 0.0045, 0.0209], p1: [0.006, 0.0004, 0.0028]}
  link_4:   # mesh kr6r700sixx/collision/link_4.stl, ROS-I frame -> ours: + [-0.365, 0.0, 0.0]; the wrist end stops one radius before the wrist centre (the fork around joint 5 is link_5's primitive), so the flange bends as far as the real fork allows
    - {name: body, type: capsule, radius: 0.081, p0: [-0.2046, 0.004, 0.0035], p1: [-0.081, 0.004, 0.0035]}
  link_5:   # mesh kr6_agilus/collision/link_5.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; capped at the flange plane too (joint 6 turns about the flange normal, fixed in this link); after capping, mesh points up to 10 mm outside (flange rim)
    - {name: body, type: capsule, radius: 0.056, p0: [0.0063, 0.0019, 0.0001], p1: [0.023, 0.0019, 0.0001]}
  link_6:   # mesh kr6_agilus/collision/link_6.stl, ROS-I frame -> ours: + [0.08, 0.0, 0.0]; along the flange normal, capped so it ends at the flange plane (tool0, 0.080 from the wrist centre), 1 mm short of it: the torch mounts on tool0; after capping, mesh points up to 7 mm outside (flange rim)
    - {name: flange, type: sphere, radius: 0.026, p0: [0.053, -0.0001, 0.0]}

# Link pairs never checked for self-collision.
disabled_collision_pairs:
  # adjacent links: their primitives overlap at the joint by construction
  - [base_link, link_1]
  - [link_1, link_2]
  - [link_2, link_3]
  - [link_3, link_4]
  - [link_4, link_5]
  - [link_5, link_6]
  # overlapping in >= 99 % of 1500 random joint sets inside the limits (the primitives are generous around the
  # joints between them; checking them would flag every pose). Real contact between these links is not modelled.
  - [link_2, link_4]   # 100 % of samples
  - [link_4, link_6]   # 100 % of samples
  # provably apart: link_3 lies within 0.143 of the joint-3 centre, link_5 within 0.079 of the wrist centre;
  # both centres are fixed in link_3, 0.3667 apart (hypot(a2, c3)) > 0.222
  - [link_3, link_5]
  # provably apart: link_3 lies within 0.143 of the joint-3 centre, link_6 within 0.079 of the wrist centre;
  # both centres are fixed in link_3, 0.3667 apart (hypot(a2, c3)) > 0.222
  - [link_3, link_6]
