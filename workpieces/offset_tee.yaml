# Offset tee: the 30 mm branch is 20 mm off the 60 mm main pipe's axis (an asymmetric saddle: one side
# rises higher on the main pipe than the other), on a table 450 mm in front of the UR5.
# Measured (UR5 + torch22, spacing 1 mm): 0 reconfigurations, 0 gaps, the whole saddle (201.1 mm) in
# one arm configuration, 0 mm unreachable; see the summary of `seamplan plan` for the rest.
name: offset_tee
units: {length: mm, angle: deg}
robot: ur5
tool: torch22
workpiece:
  pose: {xyz: [450, 0, 0], rpy: [0, 0, 0]}
  solids:
    - {name: main,   cylinder: {radius: 60, length: 500, center: [0, 0, 120], axis: [1, 0, 0]}}
    - {name: branch, cylinder: {radius: 30, length: 150, center: [0, -20, 195], axis: [0, 0, 1]}}
seams:
  - {name: saddle, intersection: [main, branch]}
process:
  travel_speed: 8
  work_angle: 0
  travel_angle: 10
  standoff: 15
  spacing: 1
obstacles:
  - {name: table, floor: {z: 0}}
