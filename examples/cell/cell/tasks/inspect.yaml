# A skill sequence: inspect every part in the tray (the compound skill loops until none is left).
#   skiros run cell/tasks/inspect.yaml
name: inspect the tray
scene: ../scenes/cell.ttl   # relative to this file
robot: ":robot"
sequence:
  - skill: cell:InspectAll
    params: {container: ":tray"}
