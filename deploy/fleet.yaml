# Two robots, one hall (issue 13): the world-model server, one simulation of the hall (both robots in
# one PyBullet world), each robot's arm and base skill managers on the served devices of its robot,
# and each robot's kitting order, started at the same time. See docs/fleet.md.
#
#   skiros launch deploy/fleet.yaml            # ends when both orders have ended
#   skiros launch deploy/fleet.yaml --check    # checks the file, its files and ports; starts nothing
name: fleet hall
world: zenoh://127.0.0.1:7447/fleet_hall

components:
  wm:
    kind: wm
    scene: fleet_hall.ttl                        # parts announced per pallet side, no poses: the robots detect them
  sim:                                           # both robots in one world; every skill manager drives its clock
    kind: sim
    task: ../tasks/hall_order_a.yaml             # the hall's simulation: section (the same in both orders)
    port: 7448
  arm_a:
    kind: skills
    robot: ":robot_a"
    subsystem: arm
    task: ../tasks/hall_order_a.yaml
    sim: sim
    offer: [ks:FetchPart, ks:PlacePart]          # what this subsystem does (it keeps the rest for its compound skills)
    restarts: 1                                  # a manager that dies is started again (its order waits for it)
  base_a:
    kind: skills
    robot: ":robot_a"
    subsystem: base
    task: ../tasks/hall_order_a.yaml
    sim: sim
    offer: [ks:DriveTo]                          # what this subsystem does (it keeps the rest for its compound skills)
    restarts: 1                                  # a manager that dies is started again (its order waits for it)
  arm_b:
    kind: skills
    robot: ":robot_b"
    subsystem: arm
    task: ../tasks/hall_order_b.yaml
    sim: sim
    offer: [ks:FetchPart, ks:PlacePart]          # what this subsystem does (it keeps the rest for its compound skills)
    restarts: 1                                  # a manager that dies is started again (its order waits for it)
  base_b:
    kind: skills
    robot: ":robot_b"
    subsystem: base
    task: ../tasks/hall_order_b.yaml
    sim: sim
    offer: [ks:DriveTo]                          # what this subsystem does (it keeps the rest for its compound skills)
    restarts: 1                                  # a manager that dies is started again (its order waits for it)
  order_a:
    kind: task
    task: ../tasks/hall_order_a.yaml
  order_b:
    kind: task
    task: ../tasks/hall_order_b.yaml
