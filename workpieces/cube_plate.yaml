# A 60 mm cube standing on a 10 mm plate (workpieces/cad/cube_plate.step, two STEP bodies), welded
# all round with one fillet: the joint is found automatically (`seams: auto`, the contact edges of
# the two bodies) and keeps its four sharp corners. At each corner the TCP stays on the corner point
# while the torch turns by 90 deg about it (process.pivot_speed), so the square is one continuous
# weld: 240 mm, no lift-off at a corner, no spline rounding it off.
# Measured (UR5 + torch22, spacing 1 mm): see README (seamplan plan workpieces/cube_plate.yaml).
name: cube_plate
units: {length: mm, angle: deg}
robot: ur5
tool: torch22
workpiece:
  file: cad/cube_plate.step
  pose: {xyz: [460, 0, 20], rpy: [0, 0, 0]}
seams:
  - {name: fillet, auto: {sources: [contact]}}
process:
  travel_speed: 8
  work_angle: 0
  travel_angle: 10
  spacing: 1
  pivot_speed: 60          # deg/s about a corner
planner:
  home: [0, -100, 60, -50, -90, 0]
obstacles:
  - {name: table, floor: {z: 0}}
