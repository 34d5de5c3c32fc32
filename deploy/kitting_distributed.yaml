# Seed 002's kitting run in four processes: the world-model server, the simulation (the PyBullet
# twin following the served world, its devices served over Zenoh), the robot's skill manager driving
# the served devices, and the task (its steps dispatched to that manager). See docs/fleet.md.
#
#   skiros launch deploy/kitting_distributed.yaml
#
name: kitting lab, distributed
world: zenoh://127.0.0.1:7447/kitting_experiment

components:
  wm:
    kind: wm
    scene: kitting_experiment.ttl                # no parts known: the robot detects them
  sim:                                           # the simulation of the task's simulation: section
    kind: sim
    task: ../tasks/kitting_lab.yaml
    port: 7448                                   # its devices at zenoh://127.0.0.1:7448/kitting_experiment
  robot:                                         # the robot's skills, on the served devices
    kind: skills
    robot: ":robot"
    subsystem: robot
    task: ../tasks/kitting_lab.yaml              # its robot and rate; the simulation's scene is checked
    sim: sim                                     # the devices of the sim component
  order:
    kind: task
    task: ../tasks/kitting_lab.yaml
    trace: ../out/traces/kitting_lab-distributed.jsonl
