# A ball (radius 80 mm) sunk into a plate: a ring seam on the sphere (a tilted plane section, like the
# paper's real-world curve on a sphere) and the fillet where the ball meets the plate.
name: sphere_ring
units: {length: mm, angle: deg}
robot: ur5
tool: torch22
workpiece:
  pose: {xyz: [480, 0, 50], rpy: [0, 0, 0]}
  solids:
    - {name: plate, box: {size: [300, 300, 30], center: [0, 0, -15]}}   # thick enough to hold the ball
    - {name: ball,  sphere: {radius: 80, center: [0, 0, 60]}}
seams:
  - {name: ring, on_surface: ball, plane: {point: [0, 0, 110], normal: [0, 0.25, 1]}}
  - {name: base, intersection: [plate, ball]}
process:
  travel_speed: 8
  work_angle: 0
  travel_angle: 10
  standoff: 15
  spacing: 1
