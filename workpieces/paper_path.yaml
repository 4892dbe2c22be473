# Paper-style task-space path (case study of the min-reconfiguration paper, section V-A): four TCP
# waypoints joined by a cubic position spline with slerp orientation, 301 samples uniform in the curve
# parameter; a ground plane and a spherical obstacle near the third waypoint. The poses are TCP poses
# as given (no work/travel angle, no stand-off). No workpiece.
name: paper_path
units: {length: m, angle: deg}
robot: ur5
tool: torch22
seams:
  - name: path
    interpolate: cubic
    samples: 301
    waypoints:
      - {xyz: [0.40, -0.35, 0.06], rpy: [180, 0, 0]}
      - {xyz: [0.55, -0.10, 0.25], rpy: [180, 20, 0]}
      - {xyz: [0.45, 0.20, 0.35], rpy: [180, 0, 45]}
      - {xyz: [0.15, 0.45, 0.25], rpy: [160, 0, 90]}
obstacles:
  - {name: floor, floor: {z: -0.005}}     # 5 mm below the robot's base plate
  - {name: ball, sphere: {radius: 0.08, center: [0.25, 0.12, 0.60]}}
process:
  travel_speed: 0.01
