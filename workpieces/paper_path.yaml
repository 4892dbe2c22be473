# Paper-style task-space path (case study of the min-reconfiguration paper, section V-A): four TCP
# stations joined by a cubic position spline with slerp orientation, 301 samples uniform in the curve
# parameter; a ground plane and a spherical obstacle. The poses are TCP poses as given (no work/travel
# angle, no stand-off); no workpiece. The path starts 30 mm above the ground, where the ground already
# rules out two of the arm configurations, climbs past the robot's front and ends on its left; the ball
# (r 100 mm) hangs 0.55 m above the ground in front of the robot, where the elbow and forearm swing
# while the torch passes the second and third stations, so it cuts the configurations into pieces and
# no single one (nor any two) can follow the whole path. Measured (UR5 + torch22): 2 reconfigurations, 0 gaps,
# 98304 optimal state sequences, 301 waypoints, path 1053.6 mm, 0 mm unreachable, cycle 115.6 s;
# `seamplan verify` ok.
name: paper_path
units: {length: m, angle: deg}
robot: ur5
tool: torch22
seams:
  - name: path
    interpolate: cubic
    samples: 301
    waypoints:
      - {xyz: [0.45, -0.40, 0.03], rpy: [180, -20, 0]}
      - {xyz: [0.50, -0.10, 0.20], rpy: [180, -15, 0]}
      - {xyz: [0.42, 0.20, 0.30], rpy: [180, 0, 45]}
      - {xyz: [0.15, 0.42, 0.22], rpy: [160, 0, 90]}
obstacles:
  - {name: floor, floor: {z: -0.005}}     # 5 mm below the robot's base plate
  - {name: ball, sphere: {radius: 0.10, center: [0.27, -0.025, 0.55]}}
planner:
  home: [-60, -90, 90, -90, -90, 0]   # the UR5 file's home (turned 60 deg to the right) would put the forearm in the ball
process:
  travel_speed: 0.01
