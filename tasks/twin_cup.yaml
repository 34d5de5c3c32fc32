name: twin cup
description: >
  Seed 004: "put the blue cup upside down on the wooden box". The robot looks at the table, builds a twin of what it sees in its own
  physics sandbox, grasps, samples nine placements, simulates and checks each in the twin and
  executes the most probable one. The objects are drawn at random by --seed.
scene: tabletop.ttl                 # ontology/scenes/tabletop.ttl: the robot and the table
robot: ":robot"
simulation: {backend: tabletop, robot: ur10}
rate: 50

sequence:
  - skill: tabletop:PlaceBySimulation
    params: {instruction: "put the blue cup upside down on the wooden box"}
