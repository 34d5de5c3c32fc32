name: truss scan
description: >
  Seed 000: for the tomato plant in front of the UR10, localize all trusses below the
  leaf-removal level. Skill A scans along the stem over the region the world model predicts,
  the association stores every feasible hypothesis in the world model, skill B looks around
  the predicted position of each truss a hypothesis misses, until one hypothesis remains
  (resolved) or nothing is left to test (undetermined). The mock plant is situation 2.1 (the
  lowest truss hidden behind a leaf); change the situation (1, 2.1-2.3, 3.1-3.3) or the scene
  (greenhouse_4truss.ttl with situation 4) and nothing else. realism: realistic draws the harder
  plant (green and half-red tomatoes, red clips and labels, partial leaves, uneven light, camera-pose
  error); trusses, spacing, first_height, tomatoes, peduncle, neighbour_distance, leaves and
  partial_leaves change its layout (docs/greenhouse.md). A plant its scene does not describe is
  refused (a truss count the scene contradicts) or ends the scan "contradicted" (a truss within reach
  of the stem that no hypothesis explains), never quietly undetermined.
scene: greenhouse_3truss.ttl          # ontology/scenes/greenhouse_3truss.ttl: the prior knowledge
robot: ":robot"
simulation:                           # the mock plant, drawn from --seed
  robot: ur10
  plant: {situation: "2.1", realism: clean}
rate: 50

sequence:
  - skill: ghskills:LocalizeTrusses
    params: {plant: ":plant", mode: mht}
