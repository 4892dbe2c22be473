# Yaskawa Motoman MH12 for seamplan.
# Sources: kinematic chain, joint names, limits, collision meshes: ROS-Industrial github.com/ros-industrial/motoman@433be15f6a27cb9a5715cc3887b1cd15ff33a8cb:motoman_mh12_support/urdf/mh12_macro.xacro
#   (copied in tests/data/rosi_chains.json); OPW parameters: github.com/ros-industrial/motoman@433be15f6a27cb9a5715cc3887b1cd15ff33a8cb:motoman_mh12_support/config/opw_parameters_mh12.yaml.
#   tests/test_opw_rosi.py checks opw_fk(kinematics) against that URDF chain (base_link -> tool0) at 600
#   random joint sets inside the limits, and these joint names/limits/OPW values against the ROS-I files.
# The URDF next to this file (yaskawa_mh12.urdf) is GENERATED from it: python -m pipeline.robot.urdf --write robots/yaskawa_mh12/robot.yaml
# Link frames of the generated URDF (aligned frames, as in ROS-I): at q = 0 every link frame is parallel to
# base_link; origins at q = 0 in base_link [m], from the OPW product at t = -offsets:
#   base_link  [0.0, 0.0, 0.0]   (base origin)
#   link_1_s   [0.0, 0.0, 0.0]
#   link_2_l   [0.155, 0.0, 0.45]
#   link_3_u   [0.155, 0.0, 1.064]
#   link_4_r   [0.795, 0.0, 1.264]
#   link_5_b   [0.795, 0.0, 1.264]
#   link_6_t   [0.795, 0.0, 1.264]
#   tool0      [0.895, 0.0, 1.264]   (c4 along the flange normal, rotation = OPW flange frame)
# URDF joint axes (sign_corrections x OPW axis at q = 0, in these frames; equal to the ROS-I axes): [0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]
units: {length: m, angle: rad, time: s}   # SI only; mass in kg, effort in N m, rate in Hz

name: yaskawa_mh12
description: Yaskawa Motoman MH12, 12 kg payload, 1440 mm reach

# OPW parameters [m] and joint convention t = q * sign_corrections - offsets, from motoman_mh12_support/config/opw_parameters_mh12.yaml
#   (file writes offsets as [0.0, 0.0, deg(-90.0), 0.0, 0.0, deg(180.0)]; written here as exact radians).
kinematics: {type: opw, a1: 0.155, a2: -0.2, b: 0.0, c1: 0.45, c2: 0.614, c3: 0.64, c4: 0.1,
             offsets: [0.0, 0.0, -1.5707963267948966, 0.0, 0.0, 3.141592653589793], sign_corrections: [1, 1, -1, -1, -1, -1]}
links: [base_link, link_1_s, link_2_l, link_3_u, link_4_r, link_5_b, link_6_t]   # ROS-I link names, root first
joints:
  names: [joint_1_s, joint_2_l, joint_3_u, joint_4_r, joint_5_b, joint_6_t]   # exactly the ROS-I joint names
  # position / velocity limits: the ROS-I xacro <limit> values, evaluated to radians (the vendor data sheet
  # was not re-checked here):
  #   joint_1_s: lower="-2.9670" upper="2.9670" effort="648.27" velocity="3.8397"
  #   joint_2_l: lower="-1.5708" upper="2.7052" effort="874.65" velocity="3.4906"
  #   joint_3_u: lower="-1.4835" upper="2.6179" effort="257.25" velocity="3.8397"
  #   joint_4_r: lower="-3.1415" upper="3.1415" effort="74.97" velocity="7.1558"
  #   joint_5_b: lower="-2.3562" upper="2.3562" effort="44.69" velocity="7.1558"
  #   joint_6_t: lower="-6.2832" upper="6.2832" effort="14.80" velocity="10.6465"
  lower: [-2.967, -1.5708, -1.4835, -3.1415, -2.3562, -6.2832]   # [rad]
  upper: [2.967, 2.7052, 2.6179, 3.1415, 2.3562, 6.2832]   # [rad]
  velocity: [3.8397, 3.4906, 3.8397, 7.1558, 7.1558, 10.6465]   # [rad/s]
  # acceleration / jerk: the vendor publishes none (and the ROS-I URDF has none). Chosen conservatively for
  # smooth welding motion: acceleration = 2 x velocity (full speed in 0.5 s), jerk = 25 x acceleration
  # (acceleration ramp 40 ms); same ratios as the bundled UR5 (8 rad/s^2 at pi rad/s, 200 rad/s^3).
  acceleration: [7.679, 6.981, 7.679, 14.312, 14.312, 21.293]   # [rad/s^2]
  jerk: [192.0, 174.5, 192.0, 357.8, 357.8, 532.3]   # [rad/s^3]
  effort: [648.27, 874.65, 257.25, 74.97, 44.69, 14.8]   # [N m], URDF only; ROS-I xacro values verbatim

controller_rate: 250.0   # [Hz] MotoROS interpolates at the controller's interpolation period, read at start-up (ros-industrial/motoman@433be15 motoman_driver/MotoPlus/Controller.c:154 GP_getInterpolationPeriod); "usually 4 ms" (Yaskawa, ros-industrial/motoman#219) -> 250 Hz

# Parked pose, torch (tool0 z) pointing straight down in front of the robot [rad]: OPW angles t1 = t4 = t6 at
# their q = 0 values, upper arm t2 = 10 deg forward of vertical, elbow t3 = 145 deg, t5 = 180 - t2 - t3 deg;
# opw_fk: tool0 at [0.713, 0.0, 0.459] m, z axis [0.0, 0.0, -1.0]; capsules below clear by >= 0.161 m
# (closest enabled pair link_2_l-link_4_r).
home: [0.0, 0.17453292519943295, -0.9599310885968813, 0.0, -0.4363323129985824, 0.0]

# Link masses [kg]: APPROXIMATE. Total 130.0 kg = Yaskawa MH12 data sheet, 130 kg (from memory, not re-checked here),
# split over the links in proportion to the volumes of the collision primitives below (at least 0.1 kg);
# not vendor data.
masses: {base_link: 22.5, link_1_s: 47.2, link_2_l: 19.1, link_3_u: 27.1, link_4_r: 12.0, link_5_b: 1.7, link_6_t: 0.5}

# Collision primitives per link, in that link's frame above [m]. capsule = points within `radius` of the segment
# p0-p1; cylinder = flat-ended cylinder around p0-p1. Each is fitted to the ROS-I collision mesh of the link
# (vertices + 4000 surface samples, trimesh), shifted from the ROS-I link frame into ours by the origin
# difference at q = 0 (both frames are aligned): axis = the best of x/y/z/principal axis by volume,
# centre line through the (approximate) minimum enclosing circle, radius = max distance + 5 mm,
# end points just covering every point. Not CAD-exact, a few mm generous.
collision:
  base_link:   # mesh collision/mh12_base_link.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; vertical cylinder from z = 0 (the base plate) up
    - {name: base, type: cylinder, radius: 0.264, p0: [-0.0662, -0.0015, 0.0], p1: [-0.0662, -0.0015, 0.1795]}
  link_1_s:   # mesh collision/mh12_link_1_s.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.45]
    - {name: body, type: capsule, radius: 0.230, p0: [0.1153, 0.0421, 0.3496], p1: [-0.0256, -0.0052, 0.2386]}
  link_2_l:   # mesh collision/mh12_link_2_l.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]
    - {name: body, type: capsule, radius: 0.121, p0: [-0.0105, -0.1149, 0.013], p1: [-0.0092, -0.1244, 0.5773]}
  link_3_u:   # mesh collision/mh12_link_3_u.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]
    - {name: body, type: capsule, radius: 0.180, p0: [0.1499, -0.0508, 0.1995], p1: [0.019, 0.0323, 0.0401]}
  link_4_r:   # mesh collision/mh12_link_4_r.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; the wrist end stops one radius before the wrist centre (the fork around joint 5 is link_5's primitive), so the flange bends as far as the real fork allows
    - {name: body, type: capsule, radius: 0.119, p0: [-0.119, -0.0014, 0.0085], p1: [-0.3297, 0.0063, 0.033]}
  link_5_b:   # mesh collision/mh12_link_5_b.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; capped at the flange plane too (joint 6 turns about the flange normal, fixed in this link); after capping, mesh points up to 27 mm outside (flange rim)
    - {name: body, type: capsule, radius: 0.086, p0: [0.013, -0.0002, -0.0023], p1: [0.0051, 0.0022, -0.0062]}
  link_6_t:   # mesh collision/mh12_link_6_t.stl, ROS-I frame -> ours: + [0.0, 0.0, 0.0]; along the flange normal, capped so it ends at the flange plane (tool0, 0.100 from the wrist centre), 1 mm short of it: the torch mounts on tool0; after capping, mesh points up to 17 mm outside (flange rim)
    - {name: flange, type: sphere, radius: 0.058, p0: [0.041, -0.0007, 0.0001]}

# Link pairs never checked for self-collision.
disabled_collision_pairs:
  # adjacent links: their primitives overlap at the joint by construction
  - [base_link, link_1_s]
  - [link_1_s, link_2_l]
  - [link_2_l, link_3_u]
  - [link_3_u, link_4_r]
  - [link_4_r, link_5_b]
  - [link_5_b, link_6_t]
  # overlapping in >= 99 % of 1500 random joint sets inside the limits (the primitives are generous around the
  # joints between them; checking them would flag every pose). Real contact between these links is not modelled.
  - [link_4_r, link_6_t]   # 100 % of samples
  # provably apart: link_3_u lies within 0.434 of the joint-3 centre, link_5_b within 0.099 of the wrist centre;
  # both centres are fixed in link_3_u, 0.6705 apart (hypot(a2, c3)) > 0.534
  - [link_3_u, link_5_b]
  # provably apart: link_3_u lies within 0.434 of the joint-3 centre, link_6_t within 0.099 of the wrist centre;
  # both centres are fixed in link_3_u, 0.6705 apart (hypot(a2, c3)) > 0.533
  - [link_3_u, link_6_t]
