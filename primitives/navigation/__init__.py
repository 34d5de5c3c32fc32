"""Navigation primitives (seed 001 §7.1, §8): an occupancy grid from range scans, cost maps as
weighted layers, minimum-cost grid paths, and the ``navigation_map`` primitive that holds the map
and drives the base along paths.

* :mod:`~primitives.navigation.occupancy` — the grid and its evidence (hits, rays passed through);
* :mod:`~primitives.navigation.costmap` — layers (obstacles, predicted buildings, preferences,
  cover) and their weighted sum;
* :mod:`~primitives.navigation.paths` — minimum-cost paths and cost-to-go fields
  (``skimage.graph.MCP_Geometric``), line-of-sight smoothing;
* :mod:`~primitives.navigation.service` — the primitive skills call.
"""
