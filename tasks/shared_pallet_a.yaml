# Robot A's order on the shared pallet (ontology/scenes/shared_pallet.ttl): some alternator in its
# kit, its gripper empty. Run beside robot B's order (deploy/shared_pallet.yaml): the two draw
# from one pallet, and a part one robot has reserved is not the other's (docs/fleet.md).
name: order of robot A
scene: shared_pallet.ttl
robot: ":robot_a"
clock: wall
rate: 50

goal:
  - some: {alt: kit:Alternator}
    all:
      - {relation: skiros:contain, subject: ":compartment_a", object: $alt}
  - not:
      some: {part: skiros:Part}
      all:
        - {relation: skiros:contain, subject: ":gripper_a", object: $part}

planning:
  max_replans: 3
  skills: [common:WmPick, common:WmPlace]
