# A goal task on a world-model server and a skill manager, each in its own process (world-model-only
# skills: no simulator). See docs/fleet.md.
#
#   skiros launch deploy/wm_goal.yaml            # starts the three, ends when the task ends
#   skiros launch deploy/wm_goal.yaml --check    # checks the file, its files and ports; starts nothing
name: stock the kit, distributed
world: zenoh://127.0.0.1:7447/kitting_lab        # every component works on this world

components:
  wm:                                            # the world-model server listens at the world's address
    kind: wm
    scene: kitting_lab.ttl
  arm:                                           # the robot's skill manager (skiros skills serve)
    kind: skills
    robot: ":robot"
    subsystem: arm
  order:                                         # plans on the task's process, runs each step on `arm`
    kind: task
    task: ../tasks/wm_goal.yaml
    trace: ../out/traces/wm_goal-distributed.jsonl
