# Robot B's kitting order in the fleet hall (ontology/scenes/fleet_hall.ttl, issue 13): an alternator
# from its side of pallet 1, a compressor from its side of pallet 2, into its kit; run beside robot
# A's order on the same world and the same simulation (deploy/fleet.yaml, docs/fleet.md).
# Each step runs on the skill manager of the subsystem that offers it: the base drives, the arm
# fetches and places.
#
#   skiros launch deploy/fleet.yaml
name: hall order B
description: Robot B's kit holds an alternator in compartment A and a compressor in compartment B.
scene: fleet_hall.ttl
robot: ":robot_b"
simulation:                          # the hall's simulation, the same in both orders (skiros sim serve builds it once)
  backend: hall
  robot: ur10
  pallet_load:                       # ground truth, for the simulator only: one part on each side of each pallet
    - {pallet: ":pallet_1a", template: "kit:alternator_model", count: 1}
    - {pallet: ":pallet_1b", template: "kit:alternator_model", count: 1}
    - {pallet: ":pallet_2a", template: "kit:compressor_model", count: 1}
    - {pallet: ":pallet_2b", template: "kit:compressor_model", count: 1}
rate: 20
managers:
  ks:DriveTo: base
  ks:FetchPart: arm
  ks:PlacePart: arm

goal:
  - some: {alt: kit:Alternator}
    all:
      - {relation: skiros:contain, subject: ":compartment_b1", object: $alt}
  - some: {comp: kit:Compressor}
    all:
      - {relation: skiros:contain, subject: ":compartment_b2", object: $comp}

planning:
  planner: auto
  timeout: 10
  max_replans: 6
  manager_wait: 60                   # a skill manager that went away may come back (deploy/fleet.yaml restarts them)
  skills: [ks:DriveTo, ks:FetchPart, ks:PlacePart]
