name: sim move grasp navigate
description: >
  In simulation: move the UR10 home, above the 1 kg box on the table, approach, grasp it
  (the gripper must sense the grasp), retreat, carry it to the dock on the mobile base and
  put it on the dock table there.
scene: sim_cell.ttl                 # ontology/scenes/sim_cell.ttl
robot: ":robot"
simulation: {robot: ur10}          # build the PyBullet twin (seeded by --seed); its clock drives the ticks
rate: 50

params:
  gripper: ":gripper"
  box: ":box"

sequence:
  - skill: common:MoveArmToNamedPose
    params: {pose: home}
  - skill: common:OpenGripper
    params: {gripper: $gripper}
  - skill: common:MoveArmToPose       # the tool centre point 12 cm above the box, pointing down
    params: {target: $box, height: 0.12}
    label: above the box
  - skill: common:CartesianMove       # approach along the tool z
    params: {distance: 0.12, touching: $box}
    label: approach
  - skill: common:CloseGripper
    params: {gripper: $gripper, object: $box}
  - skill: common:CartesianMove       # retreat
    params: {distance: -0.15}
    label: retreat
  - skill: common:MoveArmToNamedPose
    params: {pose: carry}
  - skill: common:NavigateBase
    params: {location: ":nav_dock"}
  - skill: common:MoveArmToPose       # 12 cm above the place pose: the box's centre 3.5 cm over the table top
    params: {target: ":dock_table", height: 0.555}
    label: above the dock table
  - skill: common:CartesianMove
    params: {distance: 0.12}
    label: lower
  - skill: common:OpenGripper
    params: {gripper: $gripper, target: ":dock_table"}
  - skill: common:CartesianMove
    params: {distance: -0.15, touching: $box}
    label: retreat from the box
