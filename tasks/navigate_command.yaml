name: navigate by command
description: >
  Seed 001: the Husky in a town it has no map of is told to stay to the right of the car and to
  navigate quickly to a traffic barrel that is behind the car. It finds the car, predicts a
  barrel behind it where it cannot see yet, plans around the car on its right, and confirms or
  drops the prediction as the place comes into view. Test town 3 (never seen in training); the
  learned models come from out/navigation (skiros train-nav).
scene: town_husky.ttl
robot: ":robot"
simulation: {backend: town, split: test, town: 3, start: [23.7, 2.9, 1.78]}
rate: 10

sequence:
  - skill: navskills:NavigateByCommand
    params:
      command: "Stay to the right of the car; navigate quickly to a traffic barrel that is behind the car."
