# FANUC M-10iA for seamplan.
# Sources: kinematic chain, joint names, limits, collision meshes: ROS-Industrial github.com/ros-industrial/fanuc@8fee5e30e535378758ace26dfdffb8ab0403e23c:fanuc_m10ia_support/urdf/m10ia_macro.xacro
#   (copied in tests/data/rosi_chains.json); OPW parameters: github.com/ros-industrial/fanuc@8fee5e30e535378758ace26dfdffb8ab0403e23c:fanuc_m10ia_support/config/opw_parameters_m10ia.yaml.
#   tests/test_opw_rosi.py checks opw_fk(kinematics) against that URDF chain (base_link -> tool0) at 600
#   random joint sets inside the limits, and these joint names/limits/OPW values against the ROS-I files.
# The URDF next to this file (fanuc_m10ia.urdf) is GENERATED from it: python -m pipeline.robot.urdf --write robots/fanuc_m10ia/robot.yaml
# Link frames of the generated URDF (aligned frames, as in ROS-I): at q = 0 every link frame is parallel to
# base_link; origins at q = 0 in base_link [m], from the OPW product at t = -offsets:
#   base_link  [0.0, 0.0, 0.0]   (base origin)
#   link_1     [0.0, 0.0, 0.0]
#   link_2     [0.15, 0.0, 0.45]
#   link_3     [0.15, 0.0, 1.05]
#   link_4     [0.79, 0.0, 1.25]
#   link_5     [0.79, 0.0, 1.25]
#   link_6     [0.79, 0.0, 1.25]
#   tool0      [0.89, 0.0, 1.25]   (c4 along the flange normal, rotation = OPW flange frame)
# URDF joint axes (sign_corrections x OPW axis at q = 0, in these frames; equal to the ROS-I axes): [0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]
units: {length: m, angle: rad, time: s}   # SI only; mass in kg, effort in N m, rate in Hz

name: fanuc_m10ia
description: FANUC M-10iA, 10 kg payload, 1420 mm reach

# OPW parameters [m] and joint convention t = q * sign_corrections - offsets, from fanuc_m10ia_support/config/opw_parameters_m10ia.yaml
#   (file writes offsets as [0.0, 0.0, deg(-90.0), 0.0, 0.0, deg(180.0)]; written here as exact radians).
kinematics: {type: opw, a1: 0.15, a2: -0.2, b: 0.0, c1: 0.45, c2: 0.6, c3: 0.64, c4: 0.1,
             offsets: [0.0, 0.0, -1.5707963267948966, 0.0, 0.0, 3.141592653589793], sign_corrections: [1, 1, -1, -1, -1, -1]}
links: [base_link, link_1, link_2, link_3, link_4, link_5, link_6]   # ROS-I link names, root first
joints:
  names: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]   # exactly the ROS-I joint names
  # position / velocity limits: the ROS-I xacro <limit> values, evaluated to radians (the vendor data sheet
  # was not re-checked here):
  #   joint_1: lower="-3.14" upper="3.14" effort="0" velocity="3.67"
  #   joint_2: lower="-1.57" upper="2.79" effort="0" velocity="3.32"
  #   joint_3: lower="-3.14" upper="4.61" effort="0" velocity="3.67"
  #   joint_4: lower="-3.31" upper="3.31" effort="0" velocity="6.98"
  #   joint_5: lower="-3.31" upper="3.31" effort="0" velocity="6.98"
  #   joint_6: lower="-6.28" upper="6.28" effort="0" velocity="10.47"
  lower: [-3.14, -1.57, -3.14, -3.31, -3.31, -6.28]   # [rad]
  upper: [3.14, 2.79, 4.61, 3.31, 3.31, 6.28]   # [rad]
  velocity: [3.67, 3.32, 3.67, 6.98, 6.98, 10.47]   # [rad/s]
  # acceleration / jerk: the vendor publishes none (and the ROS-I URDF has none). Chosen conservatively for
  # smooth welding motion: acceleration = 2 x velocity (full speed in 0.5 s), jerk = 25 x acceleration
  # (acceleration ramp 40 ms); same ratios as the bundled UR5 (8 rad/s^2 at pi rad/s, 200 rad/s^3).
  acceleration: [7.34, 6.64, 7.34, 13.96, 13.96, 20.94]   # [rad/s^2]
  jerk: [183.5, 166.0, 183.5, 349.0, 349.0, 523.5]   # [rad/s^3]
  effort: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # [N m], URDF only; ROS-I xacro values verbatim (ROS-I gives effort="0": unknown)

controller_rate: 42.0   # [Hz] ROS-I fanuc_driver streams trajectory points through the KAREL program ros_relay, main loop LOOP_HZ = 42 (ros-industrial/fanuc@8fee5e3 fanuc_driver/karel/ros_relay.kl:137; ITP-bound, see fanuc#203/#206). No servo-rate interface in ROS-I

# Parked pose, torch (tool0 z) pointing straight down in front of the robot [rad]: OPW angles t1 = t4 = t6 at
# their q = 0 values, upper arm t2 = 10 deg forward of vertical, elbow t3 = 145 deg, t5 = 180 - t2 - t3 deg;
# opw_fk: tool0 at [0.706, 0.0, 0.445] m, z axis [0.0, 0.0, -1.0]; capsules below clear by >= 0.073 m
# (closest enabled pair base_link-link_2).
home: [0.0, 0.17453292519943295, -0.9599310885968813, 0.0, -0.4363323129985824, 0.0]

# Link masses [kg]: APPROXIMATE. Total 130.0 kg = FANUC M-10iA data sheet, 130 kg (from memory, not re-checked here),
# split over the links in proportion to the volumes of the collision primitives below (at least 0.1 kg);
# not vendor data.
masses: {base_link: 32.7, link_1: 38.1, link_2: 21.4, link_3: 25.0, link_4: 11.2, link_5: 1.5, link_6: 0.2}

# Collision primitives per link, in that link's frame above [m]. capsule = points within `radius` of the segment
# p0-p1; cylinder = flat-ended cylinder around p0-p1. Each is fitted to the ROS-I collision mesh of the link
# (vertices + 4000 surface samples, trimesh), shifted from the ROS-I link frame into ours by the origin
# difference at q = 0 (both frames are aligned): axis = the best of x/y/z/principal axis by volume,
# centre line through the (approximate) minimum enclosing circle, radius = max distance + 5 mm,
# end points just covering every point. Not CAD-exact, a few mm generous.
collision:
  base_link:   # mesh m10ia/collision/base_link.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; vertical cylinder from z = 0 (the base plate) up
    - {name: base, type: cylinder, radius: 0.198, p0: [0.0004, 0.0015, 0.0], p1: [0.0004, 0.0015, 0.283]}
  link_1:   # mesh m10ia/collision/link_1.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.45]
    - {name: body, type: capsule, radius: 0.196, p0: [0.0692, 0.031, 0.4241], p1: [0.0043, 0.014, 0.3924]}
  link_2:   # mesh m10ia/collision/link_2.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]
    - {name: body, type: capsule, radius: 0.101, p0: [0.0003, -0.1101, 0.0068], p1: [-0.0003, -0.1341, 0.5826]}
  link_3:   # mesh m10ia/collision/link_3.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]
    - {name: body, type: capsule, radius: 0.154, p0: [0.1085, -0.0095, 0.147], p1: [0.046, 0.0007, 0.0062]}
  link_4:   # mesh m10ia/collision/link_4.stl, ROS-I frame -> ours: + [-0.64, 0.0, 0.0]; the wrist end stops one radius before the wrist centre (the fork around joint 5 is link_5's primitive), so the flange bends as far as the real fork allows
    - {name: body, type: capsule, radius: 0.087, p0: [-0.087, -0.0615, 0.0004], p1: [-0.4171, -0.0263, -0.0001]}
  link_5:   # mesh m10ia/collision/link_5.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; capped at the flange plane too (joint 6 turns about the flange normal, fixed in this link); after capping, mesh points up to 9 mm outside (flange rim)
    - {name: body, type: capsule, radius: 0.065, p0: [0.034, -0.0094, -0.0002], p1: [0.0086, -0.0284, 0.0001]}
  link_6:   # mesh m10ia/collision/link_6.stl, ROS-I frame -> ours: + [0.1, 0.0, 0.0]; along the flange normal, capped so it ends at the flange plane (tool0, 0.100 from the wrist centre), 1 mm short of it: the torch mounts on tool0; after capping, mesh points up to 12 mm outside (flange rim)
    - {name: flange, type: sphere, radius: 0.037, p0: [0.062, 0.0, -0.0002]}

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
  # provably apart: link_3 lies within 0.336 of the joint-3 centre, link_5 within 0.100 of the wrist centre;
  # both centres are fixed in link_3, 0.6705 apart (hypot(a2, c3)) > 0.436
  - [link_3, link_5]
  # provably apart: link_3 lies within 0.336 of the joint-3 centre, link_6 within 0.099 of the wrist centre;
  # both centres are fixed in link_3, 0.6705 apart (hypot(a2, c3)) > 0.435
  - [link_3, link_6]
