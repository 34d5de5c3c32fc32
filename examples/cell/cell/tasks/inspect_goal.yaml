# A goal state: every part inspected. The planner finds the steps from the skill descriptions.
#   skiros plan cell/tasks/inspect_goal.yaml --why
#   skiros run cell/tasks/inspect_goal.yaml
name: every part inspected
scene: ../scenes/cell.ttl
robot: ":robot"
goal:
  - forall: {part: skiros:Part}
    all:
      - {property: cell:inspected, subject: $part, value: true}
planning:                            # optional
  timeout: 10                        # seconds per planner call
  max_replans: 3                     # plans again after a failure, this many times at most
