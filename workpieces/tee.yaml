# Pipe tee: a 60 mm main pipe with a 30 mm branch on a welding table 450 mm in front of a UR5 that is
# mounted 325 mm in front of the cell wall; the default demo of `seamplan plan`.
#
# Going once around the branch the torch always points at the branch axis, so the wrist circles the
# branch and, on the robot's side of the saddle, the elbow folds back behind the robot. Without the
# wall one arm configuration welds the whole saddle; the wall blocks each configuration's elbow on part
# of that side, so the planner must switch once. The seam starts on the robot's side (`start`), where
# several configurations are free; from the default start (the far side, one configuration) it takes 2.
# Measured (UR5 + torch22, spacing 1 mm): 1 reconfiguration, 0 gaps, 1792 optimal state sequences,
# 208 waypoints (193 + 15 inserted by rule 3), seam 191.8 mm, 0 mm unreachable, cycle 34.8 s,
# `seamplan verify` ok.
name: tee
units: {length: mm, angle: deg}
robot: ur5
tool: torch22
workpiece:
  pose: {xyz: [460, 0, 0], rpy: [0, 0, 0]}
  solids:
    - {name: main,   cylinder: {radius: 60, length: 500, center: [0, 0, 60], axis: [1, 0, 0]}}
    - {name: branch, cylinder: {radius: 30, length: 150, center: [0, 0, 135], axis: [0, 0, 1]}}
seams:
  # start at the saddle point nearest the robot (part frame), counter-clockwise seen from above
  - {name: saddle, intersection: [main, branch], start: [-30, 0, 120]}
process:
  travel_speed: 8
  work_angle: 0
  travel_angle: 10
  standoff: 15
  spacing: 1
planner:
  home: [0, -100, 60, -50, -90, 0]   # torch parked ~250 mm above the pipe (the UR5 file's home dips it onto the pipe)
obstacles:
  - {name: table, floor: {z: 0}}                                          # the main pipe lies on it
  - {name: wall, box: {size: [50, 1600, 1200], center: [-350, 0, 600]}}   # cell wall behind the robot
