# Lateral: a 30 mm branch entering a 60 mm main pipe at 45 deg (the branch axis runs from the main
# axis up and towards +x).
name: lateral
units: {length: mm, angle: deg}
robot: ur5
tool: torch22
workpiece:
  pose: {xyz: [480, 0, 0], rpy: [0, 0, 0]}
  solids:
    - {name: main,   cylinder: {radius: 60, length: 500, center: [0, 0, 120], axis: [1, 0, 0]}}
    # bottom cap centred on the main axis: center = (0, 0, 120) + 100 * (cos 45, 0, sin 45)
    - {name: branch, cylinder: {radius: 30, length: 200, center: [70.710678, 0, 190.710678], axis: [1, 0, 1]}}
seams:
  - {name: saddle, intersection: [main, branch]}
process:
  travel_speed: 8
  work_angle: 0
  travel_angle: 10
  standoff: 15
  spacing: 1
