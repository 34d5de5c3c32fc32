# Pick a part from the pallet and put it into compartment A of the kitting box, with the
# common skills that change only the world model (no simulator needed).
#
#   skiros run tasks/wm_pick_place.yaml
name: pick and place one part
description: Take one part from the pallet and put it into compartment A.
scene: kitting_lab.ttl          # a scene shipped in ontology/scenes (or a path relative to this file)
robot: ":robot"                 # the skills are registered as this robot's skiros:hasSkill
clock: simulated
rate: 50

params:                         # task variables: shared by the steps through $name and remap
  part: null                    # null: the pick infers it (a part in the location)
  gripper: ":gripper"
  pallet: ":pallet"
  kit: ":compartment_a"

sequence:
  - skill: common:WmPick
    params: {gripper: $gripper, location: $pallet}
    remap: {object: part}       # the picked part is written to the variable `part`...
  - skill: common:Wait
    params: {duration: 0.5}
  - skill: common:WmPlace
    params: {gripper: $gripper, target: $kit}
    remap: {object: part}       # ...and read back here
