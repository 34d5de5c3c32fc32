# A kitting order as a goal over a world with two pallets (issue 6 item 6, docs/planning.md).
#
#   skiros plan tasks/kitting_order.yaml       # print the plan: fetch, place, drive, fetch, place
#   skiros run  tasks/kitting_order.yaml       # plan, run in the simulation, re-plan on failures
#
# The logistics system announced two alternators on pallet 1 and two compressors on pallet 2
# (ontology/scenes/kitting_two_pallets.ttl: part elements without poses). In the simulation
# one of the "alternators" on pallet 1 is a compressor (a wrong part): the robot verifies it,
# reports it to the simulated operator (who takes it away), marks the announced part rejected
# and plans again with the other alternator.
name: kitting order
description: Kit K holds one alternator in compartment A and one compressor in compartment B.
scene: kitting_two_pallets.ttl
robot: ":robot"
simulation:
  robot: ur10
  pallet_load:                       # ground truth, for the simulator only
    - {pallet: ":pallet_1", template: "kit:alternator_model", count: 1}
    - {pallet: ":pallet_1", template: "kit:compressor_model", count: 1, right: false}
    - {pallet: ":pallet_2", template: "kit:compressor_model", count: 2}
  operator: auto
  faults: [slip_once]                # the first lifted part slips out of the fingers (injected)
rate: 20

goal:
  - some: {alt: kit:Alternator}
    all:
      - {relation: skiros:contain, subject: ":compartment_a", object: $alt}
  - some: {comp: kit:Compressor}
    all:
      - {relation: skiros:contain, subject: ":compartment_b", object: $comp}

planning:
  planner: auto
  timeout: 10
  max_replans: 6
  skills: [ks:DriveTo, ks:FetchPart, ks:PlacePart]
