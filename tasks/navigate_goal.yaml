# The navigation of tasks/navigate_command.yaml as a goal: the scene holds the order (a nav:Command
# with its text), the goal is that it is reached, and the planner finds navskills:FollowCommand,
# the NavigateByCommand loop for a command element. See docs/navigation.md.
#
#   skiros plan tasks/navigate_goal.yaml      # the one-step plan
#   skiros run tasks/navigate_goal.yaml       # plan, then drive to the barrel behind the car
name: follow the order
description: >
  Seed 001 as a goal: the order in the world model ("Stay to the right of the car; navigate
  quickly to a traffic barrel that is behind the car.") is to be reached. Test town 3; the learned
  models come from out/navigation (skiros train-nav).
scene: town_husky_order.ttl
robot: ":robot"
simulation: {backend: town, split: test, town: 3, start: [23.7, 2.9, 1.78]}
rate: 10

goal:
  - {property: nav:commandReached, subject: ":order", value: true}

planning:
  skills: [navskills:FollowCommand]
  max_replans: 1
