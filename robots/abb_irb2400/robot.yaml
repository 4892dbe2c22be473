# ABB IRB 2400/10 for seamplan.
# Sources: kinematic chain, joint names, limits, collision meshes: ROS-Industrial github.com/ros-industrial/abb@77db19bdb098f50d9569d1cab03ee657627e934e:abb_irb2400_support/urdf/irb2400_macro.xacro
#   (copied in tests/data/rosi_chains.json); OPW parameters: no OPW file in ros-industrial/abb abb_irb2400_support; table in shared/reference/opw-and-controllers.md = opw_kinematics include/opw_kinematics/opw_parameters_examples.h makeIrb2400_10().
#   tests/test_opw_rosi.py checks opw_fk(kinematics) against that URDF chain (base_link -> tool0) at 600
#   random joint sets inside the limits, and these joint names/limits/OPW values against the ROS-I files.
# The URDF next to this file (abb_irb2400.urdf) is GENERATED from it: python -m pipeline.robot.urdf --write robots/abb_irb2400/robot.yaml
# Link frames of the generated URDF (aligned frames, as in ROS-I): at q = 0 every link frame is parallel to
# base_link; origins at q = 0 in base_link [m], from the OPW product at t = -offsets:
#   base_link  [0.0, 0.0, 0.0]   (base origin)
#   link_1     [0.0, 0.0, 0.0]
#   link_2     [0.1, 0.0, 0.615]
#   link_3     [0.1, 0.0, 1.32]
#   link_4     [0.855, 0.0, 1.455]
#   link_5     [0.855, 0.0, 1.455]
#   link_6     [0.855, 0.0, 1.455]
#   tool0      [0.94, 0.0, 1.455]   (c4 along the flange normal, rotation = OPW flange frame)
# URDF joint axes (sign_corrections x OPW axis at q = 0, in these frames; equal to the ROS-I axes): [0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]
units: {length: m, angle: rad, time: s}   # SI only; mass in kg, effort in N m, rate in Hz

name: abb_irb2400
description: ABB IRB 2400/10, 10 kg payload, 1.55 m reach

# OPW parameters [m] and joint convention t = q * sign_corrections - offsets, from opw_kinematics
#   (file writes offsets as [0, 0, -90 deg, 0, 0, 0]; written here as exact radians).
kinematics: {type: opw, a1: 0.1, a2: -0.135, b: 0.0, c1: 0.615, c2: 0.705, c3: 0.755, c4: 0.085,
             offsets: [0.0, 0.0, -1.5707963267948966, 0.0, 0.0, 0.0], sign_corrections: [1, 1, 1, 1, 1, 1]}
links: [base_link, link_1, link_2, link_3, link_4, link_5, link_6]   # ROS-I link names, root first
joints:
  names: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]   # exactly the ROS-I joint names
  # position / velocity limits: the ROS-I xacro <limit> values, evaluated to radians (the vendor data sheet
  # was not re-checked here):
  #   joint_1: lower="-3.1416" upper="3.1416" effort="0" velocity="2.618"
  #   joint_2: lower="-1.7453" upper="1.9199" effort="0" velocity="2.618"
  #   joint_3: lower="-1.0472" upper="1.1345" effort="0" velocity="2.618"
  #   joint_4: lower="-3.49" upper="3.49" effort="0" velocity="6.2832"
  #   joint_5: lower="-2.0944" upper="2.0944" effort="0" velocity="6.2832"
  #   joint_6: lower="-6.9813" upper="6.9813" effort="0" velocity="7.854"
  lower: [-3.1416, -1.7453, -1.0472, -3.49, -2.0944, -6.9813]   # [rad]
  upper: [3.1416, 1.9199, 1.1345, 3.49, 2.0944, 6.9813]   # [rad]
  velocity: [2.618, 2.618, 2.618, 6.2832, 6.2832, 7.854]   # [rad/s]
  # acceleration / jerk: the vendor publishes none (and the ROS-I URDF has none). Chosen conservatively for
  # smooth welding motion: acceleration = 2 x velocity (full speed in 0.5 s), jerk = 25 x acceleration
  # (acceleration ramp 40 ms); same ratios as the bundled UR5 (8 rad/s^2 at pi rad/s, 200 rad/s^3).
  acceleration: [5.236, 5.236, 5.236, 12.566, 12.566, 15.708]   # [rad/s^2]
  jerk: [130.9, 130.9, 130.9, 314.2, 314.2, 392.7]   # [rad/s^3]
  effort: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # [N m], URDF only; ROS-I xacro values verbatim (ROS-I gives effort="0": unknown)

controller_rate: 250.0   # [Hz] ABB Externally Guided Motion (EGM), 4 ms sensor cycle = 250 Hz (ABB application manual EGM; as in the seamplan brief, not re-checked here)

# Parked pose, torch (tool0 z) pointing straight down in front of the robot [rad]: OPW angles t1 = t4 = t6 at
# their q = 0 values, upper arm t2 = 30 deg forward of vertical, elbow t3 = 135 deg, t5 = 180 - t2 - t3 deg;
# opw_fk: tool0 at [0.778, 0.0, 0.446] m, z axis [0.0, 0.0, -1.0]; capsules below clear by >= 0.060 m
# (closest enabled pair link_2-link_4).
home: [0.0, 0.5235987755982988, 0.7853981633974483, 0.0, 0.2617993877991494, 0.0]

# Link masses [kg]: APPROXIMATE. Total 380.0 kg = ABB IRB 2400 product specification, 380 kg (from memory, not re-checked here),
# split over the links in proportion to the volumes of the collision primitives below (at least 0.1 kg);
# not vendor data.
masses: {base_link: 71.2, link_1: 185.6, link_2: 73.6, link_3: 36.4, link_4: 12.0, link_5: 0.8, link_6: 0.3}

# Collision primitives per link, in that link's frame above [m]. capsule = points within `radius` of the segment
# p0-p1; cylinder = flat-ended cylinder around p0-p1. Each is fitted to the ROS-I collision mesh of the link
# (vertices + 4000 surface samples, trimesh), shifted from the ROS-I link frame into ours by the origin
# difference at q = 0 (both frames are aligned): axis = the best of x/y/z/principal axis by volume,
# centre line through the (approximate) minimum enclosing circle, radius = max distance + 5 mm,
# end points just covering every point. Not CAD-exact, a few mm generous.
collision:
  base_link:   # mesh irb2400/collision/base_link.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; vertical cylinder from z = 0 (the base plate) up
    - {name: base, type: cylinder, radius: 0.415, p0: [-0.0844, 0.0, 0.0], p1: [-0.0844, 0.0, 0.208]}
  link_1:   # mesh irb2400/collision/link_1.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]
    - {name: body, type: capsule, radius: 0.375, p0: [-0.0027, -0.0603, 0.4905], p1: [-0.0233, 0.1012, 0.4623]}
  link_2:   # mesh irb2400/collision/link_2_whole.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]
    - {name: body, type: capsule, radius: 0.209, p0: [-0.0273, -0.0071, 0.0364], p1: [-0.0535, 0.0008, 0.604]}
  link_3:   # mesh irb2400/collision/link_3.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]
    - {name: body, type: capsule, radius: 0.186, p0: [0.1306, -0.0146, 0.0879], p1: [-0.1537, -0.0277, 0.0636]}
  link_4:   # mesh irb2400/collision/link_4.stl, ROS-I frame -> ours: + [-0.497, 0.0, 0.0]; the wrist end stops one radius before the wrist centre (the fork around joint 5 is link_5's primitive), so the flange bends as far as the real fork allows
    - {name: body, type: capsule, radius: 0.104, p0: [-0.4369, 0.0027, -0.0001], p1: [-0.104, 0.0027, -0.0001]}
  link_5:   # mesh irb2400/collision/link_5.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; capped at the flange plane too (joint 6 turns about the flange normal, fixed in this link)
    - {name: body, type: sphere, radius: 0.067, p0: [0.0001, 0.0, -0.0004]}
  link_6:   # mesh irb2400/collision/link_6.stl, ROS-I frame -> ours: + [0.085, 0.0, 0.0]; along the flange normal, capped so it ends at the flange plane (tool0, 0.085 from the wrist centre), 1 mm short of it: the torch mounts on tool0; after capping, mesh points up to 12 mm outside (flange rim)
    - {name: flange, type: capsule, radius: 0.037, p0: [-0.0116, 0.0, 0.0002], p1: [0.047, 0.0, 0.0002]}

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
  # provably apart: link_3 lies within 0.354 of the joint-3 centre, link_5 within 0.067 of the wrist centre;
  # both centres are fixed in link_3, 0.7670 apart (hypot(a2, c3)) > 0.421
  - [link_3, link_5]
  # provably apart: link_3 lies within 0.354 of the joint-3 centre, link_6 within 0.084 of the wrist centre;
  # both centres are fixed in link_3, 0.7670 apart (hypot(a2, c3)) > 0.438
  - [link_3, link_6]
