# A goal state instead of a skill sequence: the planner finds the picks and places, with the
# world-model-only skills (no simulator needed). See docs/planning.md.
#
#   skiros plan tasks/wm_goal.yaml             # print the plan
#   skiros pddl tasks/wm_goal.yaml --out out/pddl
#   skiros run tasks/wm_goal.yaml              # plan, run, re-plan on failures
name: stock the kit
description: Some alternator in compartment A, the compressor in compartment B, and nothing left in the gripper.
scene: kitting_lab.ttl
robot: ":robot"
clock: simulated
rate: 50

goal:
  - some: {alt: kit:Alternator}            # "some alternator is in compartment A"
    all:
      - {relation: skiros:contain, subject: ":compartment_a", object: $alt}
  - {relation: skiros:contain, subject: ":compartment_b", object: ":compressor_1"}
  - not:                                   # the gripper ends empty
      some: {part: skiros:Part}
      all:
        - {relation: skiros:contain, subject: ":gripper", object: $part}

planning:
  planner: auto                            # fast-downward, else pyperplan
  timeout: 10                              # seconds per planner call
  max_replans: 3
  skills: [common:WmPick, common:WmPlace]
