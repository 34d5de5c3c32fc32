# Two robots, one pallet, one world: each robot's skill manager in its own process, each robot's order
# in its own, all on one world-model server (world-model-only skills). The two orders draw from the
# shared pallet at once; a part one robot has reserved is never the other's (docs/fleet.md).
#
#   skiros launch deploy/shared_pallet.yaml
name: two orders, one pallet
world: zenoh://127.0.0.1:7447/shared_pallet

components:
  wm:
    kind: wm
    scene: shared_pallet.ttl
  arm_a:
    kind: skills
    robot: ":robot_a"
    subsystem: arm
  arm_b:
    kind: skills
    robot: ":robot_b"
    subsystem: arm
  order_a:
    kind: task
    task: ../tasks/shared_pallet_a.yaml
  order_b:
    kind: task
    task: ../tasks/shared_pallet_b.yaml
