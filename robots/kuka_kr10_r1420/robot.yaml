# KUKA KR 10 R1420 (KR CYBERTECH nano) for seamplan.
# Sources: kinematic chain, joint names, limits, collision meshes: ROS-Industrial github.com/ros-industrial/kuka_experimental@e78bbd15edb2b39c9053ff3b963ef2947e10a531:kuka_kr10_support/urdf/kr10r1420_macro.xacro
#   (copied in tests/data/rosi_chains.json); OPW parameters: github.com/ros-industrial/kuka_experimental@e78bbd15edb2b39c9053ff3b963ef2947e10a531:kuka_kr10_support/config/opw_parameters_kr10r1420.yaml.
#   tests/test_opw_rosi.py checks opw_fk(kinematics) against that URDF chain (base_link -> tool0) at 600
#   random joint sets inside the limits, and these joint names/limits/OPW values against the ROS-I files.
# The URDF next to this file (kuka_kr10_r1420.urdf) is GENERATED from it: python -m pipeline.robot.urdf --write robots/kuka_kr10_r1420/robot.yaml
# Link frames of the generated URDF (aligned frames, as in ROS-I): at q = 0 every link frame is parallel to
# base_link; origins at q = 0 in base_link [m], from the OPW product at t = -offsets:
#   base_link  [0.0, 0.0, 0.0]   (base origin)
#   link_1     [0.0, 0.0, 0.0]
#   link_2     [0.15, 0.0, 0.45]
#   link_3     [0.76, 0.0, 0.45]
#   link_4     [1.42, 0.0, 0.47]
#   link_5     [1.42, 0.0, 0.47]
#   link_6     [1.42, 0.0, 0.47]
#   tool0      [1.5, 0.0, 0.47]   (c4 along the flange normal, rotation = OPW flange frame)
# URDF joint axes (sign_corrections x OPW axis at q = 0, in these frames; equal to the ROS-I axes): [0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]
units: {length: m, angle: rad, time: s}   # SI only; mass in kg, effort in N m, rate in Hz

name: kuka_kr10_r1420
description: KUKA KR 10 R1420, 10 kg payload, 1420 mm reach

# OPW parameters [m] and joint convention t = q * sign_corrections - offsets, from kuka_kr10_support/config/opw_parameters_kr10r1420.yaml
#   (file writes offsets as [0.0, deg(-90.0), 0.0, 0.0, 0.0, 0.0]; written here as exact radians).
kinematics: {type: opw, a1: 0.15, a2: -0.02, b: 0.0, c1: 0.45, c2: 0.61, c3: 0.66, c4: 0.08,
             offsets: [0.0, -1.5707963267948966, 0.0, 0.0, 0.0, 0.0], sign_corrections: [-1, 1, 1, -1, 1, -1]}
links: [base_link, link_1, link_2, link_3, link_4, link_5, link_6]   # ROS-I link names, root first
joints:
  names: [joint_a1, joint_a2, joint_a3, joint_a4, joint_a5, joint_a6]   # exactly the ROS-I joint names
  # position / velocity limits: the ROS-I xacro <limit> values, evaluated to radians (the vendor data sheet
  # was not re-checked here):
  #   joint_a1: effort="0" lower="${radians(-170)}" upper="${radians(170)}" velocity="${radians(220)}"
  #   joint_a2: effort="0" lower="${radians(-185)}" upper="${radians(65)}" velocity="${radians(210)}"
  #   joint_a3: effort="0" lower="${radians(-137)}" upper="${radians(163)}" velocity="${radians(270)}"
  #   joint_a4: effort="0" lower="${radians(-185)}" upper="${radians(185)}" velocity="${radians(381)}"
  #   joint_a5: effort="0" lower="${radians(-120)}" upper="${radians(120)}" velocity="${radians(311)}"
  #   joint_a6: effort="0" lower="${radians(-350)}" upper="${radians(350)}" velocity="${radians(492)}"
  lower: [-2.9670597283903604, -3.2288591161895095, -2.3911010752322315, -3.2288591161895095, -2.0943951023931953, -6.1086523819801535]   # [rad]
  upper: [2.9670597283903604, 1.1344640137963142, 2.8448866807507573, 3.2288591161895095, 2.0943951023931953, 6.1086523819801535]   # [rad]
  velocity: [3.839724354387525, 3.6651914291880923, 4.71238898038469, 6.649704450098396, 5.427973973702365, 8.587019919812102]   # [rad/s]
  # acceleration / jerk: the vendor publishes none (and the ROS-I URDF has none). Chosen conservatively for
  # smooth welding motion: acceleration = 2 x velocity (full speed in 0.5 s), jerk = 25 x acceleration
  # (acceleration ramp 40 ms); same ratios as the bundled UR5 (8 rad/s^2 at pi rad/s, 200 rad/s^3).
  acceleration: [7.679, 7.33, 9.425, 13.299, 10.856, 17.174]   # [rad/s^2]
  jerk: [192.0, 183.2, 235.6, 332.5, 271.4, 429.4]   # [rad/s^3]
  effort: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # [N m], URDF only; ROS-I xacro values verbatim (ROS-I gives effort="0": unknown)

controller_rate: 250.0   # [Hz] KUKA RSI, 4 ms cycle: ros-industrial/kuka_experimental kuka_rsi_hw_interface/krl/KR_C4/README.md ("The RSI interface operates at 250 Hz (4ms cycle)")

# Parked pose, torch (tool0 z) pointing straight down in front of the robot [rad]: OPW angles t1 = t4 = t6 at
# their q = 0 values, upper arm t2 = 15 deg forward of vertical, elbow t3 = 130 deg, t5 = 180 - t2 - t3 deg;
# opw_fk: tool0 at [0.703, 0.0, 0.43] m, z axis [0.0, 0.0, -1.0]; capsules below clear by >= 0.100 m
# (closest enabled pair base_link-link_2).
home: [0.0, -1.3089969389957472, 2.2689280275926285, 0.0, 0.6108652381980153, 0.0]

# Link masses [kg]: APPROXIMATE. Total 160.0 kg = KUKA KR CYBERTECH nano data sheet, approx. 160 kg (from memory, NOT verified here: treat as a guess),
# split over the links in proportion to the volumes of the collision primitives below (at least 0.1 kg);
# not vendor data.
masses: {base_link: 42.1, link_1: 63.0, link_2: 18.4, link_3: 30.3, link_4: 5.3, link_5: 0.8, link_6: 0.1}

# Collision primitives per link, in that link's frame above [m]. capsule = points within `radius` of the segment
# p0-p1; cylinder = flat-ended cylinder around p0-p1. Each is fitted to the ROS-I collision mesh of the link
# (vertices + 4000 surface samples, trimesh), shifted from the ROS-I link frame into ours by the origin
# difference at q = 0 (both frames are aligned): axis = the best of x/y/z/principal axis by volume,
# centre line through the (approximate) minimum enclosing circle, radius = max distance + 5 mm,
# end points just covering every point. Not CAD-exact, a few mm generous.
collision:
  base_link:   # mesh kr10r1420/collision/base_link.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; vertical cylinder from z = 0 (the base plate) up
    - {name: base, type: cylinder, radius: 0.241, p0: [-0.0426, 0.0, 0.0], p1: [-0.0426, 0.0, 0.265]}
  link_1:   # mesh kr10r1420/collision/link_1.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.45]
    - {name: body, type: capsule, radius: 0.249, p0: [0.034, -0.0117, 0.4091], p1: [0.034, 0.0273, 0.4091]}
  link_2:   # mesh kr10r1420/collision/link_2.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]
    - {name: body, type: capsule, radius: 0.098, p0: [0.0119, -0.1196, 0.0058], p1: [0.5804, -0.1196, 0.0058]}
  link_3:   # mesh kr10r1420/collision/link_3.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]
    - {name: body, type: capsule, radius: 0.164, p0: [0.2076, 0.0199, 0.016], p1: [0.0124, 0.0447, 0.0013]}
  link_4:   # mesh kr10r1420/collision/link_4.stl, ROS-I frame -> ours: + [-0.66, 0.0, 0.0]; the wrist end stops one radius before the wrist centre (the fork around joint 5 is link_5's primitive), so the flange bends as far as the real fork allows
    - {name: body, type: capsule, radius: 0.074, p0: [-0.074, 0.0038, 0.0018], p1: [-0.2669, 0.0002, 0.004]}
  link_5:   # mesh kr10r1420/collision/link_5.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; capped at the flange plane too (joint 6 turns about the flange normal, fixed in this link); after capping, mesh points up to 7 mm outside (flange rim)
    - {name: body, type: capsule, radius: 0.056, p0: [0.023, -0.0004, -0.0008], p1: [0.0059, 0.0015, -0.0002]}
  link_6:   # mesh kr10r1420/collision/link_6.stl, ROS-I frame -> ours: + [0.08, 0.0, 0.0]; along the flange normal, capped so it ends at the flange plane (tool0, 0.080 from the wrist centre), 1 mm short of it: the torch mounts on tool0; after capping, mesh points up to 7 mm outside (flange rim)
    - {name: flange, type: sphere, radius: 0.026, p0: [0.053, 0.0001, 0.0]}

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
  - [link_4, link_6]   # 100 % of samples
  # provably apart: link_3 lies within 0.372 of the joint-3 centre, link_5 within 0.079 of the wrist centre;
  # both centres are fixed in link_3, 0.6603 apart (hypot(a2, c3)) > 0.451
  - [link_3, link_5]
  # provably apart: link_3 lies within 0.372 of the joint-3 centre, link_6 within 0.079 of the wrist centre;
  # both centres are fixed in link_3, 0.6603 apart (hypot(a2, c3)) > 0.451
  - [link_3, link_6]
