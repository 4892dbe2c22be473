# The pipe tee of tee.yaml (same cell, wall and home) with torch-angle windows: the welding procedure
# allows the work angle 0 ± 10 deg and the travel angle 10 ± 10 deg (push 0-20 deg), sampled every
# 5 deg (planner.angle_step: 25 orientations per waypoint). With the nominal angles the wall stops
# each arm configuration's elbow on a different stretch of the saddle and the plan reconfigures once;
# inside the windows one configuration welds the whole saddle: the torch tilts up to 10 deg in work
# and 5 deg in travel along the stretch by the wall and comes back (smoothed: at most 22 deg/s).
# Measured (UR5 + torch22, spacing 1 mm): 0 reconfigurations (tee.yaml: 1), cycle 30.23 s (35.80 s),
# 208 of 244 waypoints off the nominal angles, largest deviation 11.2 deg; `seamplan verify` ok (the
# torch's work and travel angles inside their windows, measured from FK against the part's seam).
name: tee_window
units: {length: mm, angle: deg}
robot: ur5
tool: torch22
workpiece:
  pose: {xyz: [460, 0, 0], rpy: [0, 0, 0]}
  solids:
    - {name: main,   cylinder: {radius: 60, length: 500, center: [0, 0, 70], axis: [1, 0, 0]}}
    - {name: branch, cylinder: {radius: 30, length: 150, center: [0, 0, 145], axis: [0, 0, 1]}}
seams:
  - {name: saddle, intersection: [main, branch]}
process:
  travel_speed: 8
  work_angle: 0
  travel_angle: 10
  spacing: 1
  work_angle_tolerance: 10     # the procedure allows work 0 ± 10 deg, travel 10 ± 10 deg (push)
  travel_angle_tolerance: 10
planner:
  home: [0, -100, 60, -50, -90, 0]   # torch parked ~250 mm above the pipe (the UR5 file's home dips it to the pipe)
obstacles:
  - {name: table, floor: {z: 0}}                                          # the pipe lies on 10 mm blocks
  - {name: wall, box: {size: [50, 1600, 1200], center: [-350, 0, 600]}}   # cell wall behind the robot
