# Seed 002's kitting run in three processes: the world-model server, the simulation (the PyBullet
# twin, its devices served over Zenoh) and the task, with the robot's skill manager driving the
# served devices. See docs/fleet.md.
#
#   skiros launch deploy/kitting_distributed.yaml
#
# The `sim` component needs `skiros sim serve` and the skill manager's `sim:` the device proxies
# (issue 12, item 3): until they are installed the deployment stops at the sim, naming it.
name: kitting lab, distributed
world: zenoh://127.0.0.1:7447/kitting_experiment

components:
  wm:
    kind: wm
    scene: kitting_experiment.ttl                # no parts known: the robot detects them
  sim:                                           # the simulation of the task's simulation: section
    kind: sim
    task: ../tasks/kitting_lab.yaml
  robot:                                         # the robot's skills, on the served devices
    kind: skills
    robot: ":robot"
    subsystem: robot
    sim: zenoh://127.0.0.1:7447/kitting_experiment
    rate: 20
  order:
    kind: task
    task: ../tasks/kitting_lab.yaml
    trace: ../out/traces/kitting_lab-distributed.jsonl
