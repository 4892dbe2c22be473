# An industrial arm welding: a KUKA KR 6 R700 sixx (OPW kinematics, robots/kuka_kr6_r700) with the
# torch22 torch welds the fillet of a T-joint (a web plate standing on a base plate) along the side
# facing the robot. The part lies on a fixture table 280 mm above the robot's mounting plane; the KR6's
# tight wrist range (A5 +-120 deg) and the 300 mm bent torch leave only a few placements where the whole
# seam is reachable in one configuration (this is one; 50 mm farther and 50 mm lower the same seam
# needs one reconfiguration). The clip planes keep the straight robot-side fillet of the plate/web
# intersection loop. Measured (spacing 1 mm): 250.0 mm, 251 waypoints, 0 reconfigurations, 0 gaps,
# 2 optimal state sequences (1 physical), cycle 33.7 s; `seamplan verify` ok.
name: kr6_fillet
units: {length: mm, angle: deg}
robot: kuka_kr6_r700
tool: torch22
workpiece:
  pose: {xyz: [550, 0, 300], rpy: [0, 0, 0]}
  solids:
    - {name: plate, box: {size: [200, 300, 8], center: [0, 0, 4]}}
    - {name: web, box: {size: [8, 280, 80], center: [0, 0, 47]}}
seams:
  - name: fillet
    intersection: [plate, web]
    clip:
      - {point: [0, 125, 0], normal: [0, -1, 0]}
      - {point: [0, -125, 0], normal: [0, 1, 0]}
      - {point: [0, 0, 0], normal: [-1, 0, 0]}
process:
  travel_speed: 8
  work_angle: 0
  travel_angle: 10
  spacing: 1
planner:
  home: [0, -110, 100, 0, 60, 0]   # parked high, torch down (the robot file's home is for parts on the floor)
obstacles:
  - {name: table, box: {size: [500, 800, 40], center: [650, 0, 280]}}   # fixture table, top at z = 300
