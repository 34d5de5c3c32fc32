name: kitting lab
description: >
  Seed 002's lab experiment, small: a pallet with three alternators and one wrong part (a
  compressor) that only the simulator knows. The robot detects the parts with its workspace
  camera, localizes and verifies each with the wrist camera, picks it and places it into the
  next free compartment of the kitting order, until it finds the pallet empty. It stops and
  reports the wrong part; the simulated operator takes it away and says continue.
scene: kitting_experiment.ttl        # ontology/scenes/kitting_experiment.ttl: no parts known
robot: ":robot"
simulation:
  robot: ur10
  pallet_load:                       # ground truth, for the simulator only
    - {template: "kit:alternator_model", count: 3}
    - {template: "kit:compressor_model", count: 1, right: false}
  operator: auto                     # or console: you answer on the terminal
rate: 20

sequence:
  - skill: ks:ClearPallet
    params:
      workspace_camera: ":camera_left"
      wrist_camera: ":wrist_camera"
      pallet: ":pallet"
      order: ":order"
  - skill: ks:SnapshotKit            # a PNG of the kit from the camera above it
    params: {camera: ":camera_kit", order: ":order", path: out/kitting_box.png}
