# An example cell for the CAD library: `seamplan plan workpieces/cad/PART.step --cell workpieces/cad/cell.yaml`
# or the whole folder: `seamplan batch workpieces/cad --cell workpieces/cad/cell.yaml -o outputs/cad`.
# A cell is a spec without a part: every key but the workpiece file is used for each CAD part.
units: {length: mm, angle: deg}
robot: ur5                  # the bundled UR5 (robots/ur5)
tool: torch22               # the bundled 22 deg torch; its TCP is the wire tip
workpiece:
  units: mm                 # for the unit-less *_fused.stl files (STEP files carry their own unit)
  # pose: {xyz: [450, 0, 0], rpy: [0, 0, 0]}  # default: footprint centre 450 mm in front of the robot
seams:
  # every detected joint; square corners (cube_plate, bracket, frame_corner) are welded through,
  # the torch pivoting about each corner (process.pivot_speed); auto: {corner_angle: 100} would
  # split them into straight pieces instead
  - {name: joint, auto: {}}
process: {travel_speed: 8, work_angle: 0, travel_angle: 10, spacing: 1}
planner:
  seed: 0                   # OMPL and the baselines (same input, same plan)
  clearance: 30             # lift-off/landing distance along the torch axis (the default)
obstacles:
  - {name: table, floor: {z: 0}}   # the part lies on the table
