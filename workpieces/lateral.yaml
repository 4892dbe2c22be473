# Lateral: a 30 mm branch entering a 60 mm main pipe at 45 deg, leaning towards the robot, in the
# same cell as tee.yaml (table, UR5 mounted 325 mm in front of the cell wall), 575 mm in front of it.
# In the acute crotch under the branch the torch lies almost flat, pointing away from the robot, which
# brings the wrist close to the base axis (no IK there for a fixed torch spin); the torch may therefore
# turn by -90/0/+90 deg about its own axis (`tool_spin`; the nozzle is round), which moves the flange
# of the bent torch sideways. Without the wall: 0 reconfigurations. Measured (UR5 + torch22, spacing
# 1 mm): see the numbers below.
name: lateral
units: {length: mm, angle: deg}
robot: ur5
tool: torch22
workpiece:
  pose: {xyz: [575, 0, 0], rpy: [0, 0, 180]}
  solids:
    - {name: main,   cylinder: {radius: 60, length: 500, center: [0, 0, 70], axis: [1, 0, 0]}}
    # bottom cap centred on the main axis: center = (0, 0, 70) + 100 * (cos 45, 0, sin 45)
    - {name: branch, cylinder: {radius: 30, length: 200, center: [70.710678, 0, 140.710678], axis: [1, 0, 1]}}
seams:
  - {name: saddle, intersection: [main, branch]}
process:
  travel_speed: 8
  work_angle: 0
  travel_angle: 10
  standoff: 15
  spacing: 1
planner:
  tool_spin: [-90, 90, 90]           # min, max, step: spins -90, 0, +90 deg
  home: [0, -100, 60, -50, -90, 0]   # torch parked above the pipe
obstacles:
  - {name: table, floor: {z: 0}}                                          # the pipe lies on 10 mm blocks
  - {name: wall, box: {size: [50, 1600, 1200], center: [-350, 0, 600]}}   # cell wall behind the robot
