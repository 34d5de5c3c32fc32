# Robot B's order on the shared pallet (ontology/scenes/shared_pallet.ttl): some alternator in its
# kit, its gripper empty. Run beside robot A's order (deploy/shared_pallet.yaml): the two draw
# from one pallet, and a part one robot has reserved is not the other's (docs/fleet.md).
name: order of robot B
scene: shared_pallet.ttl
robot: ":robot_b"
clock: wall
rate: 50

goal:
  - some: {alt: kit:Alternator}
    all:
      - {relation: skiros:contain, subject: ":compartment_b", object: $alt}
  - not:
      some: {part: skiros:Part}
      all:
        - {relation: skiros:contain, subject: ":gripper_b", object: $part}

planning:
  max_replans: 3
  skills: [common:WmPick, common:WmPlace]
