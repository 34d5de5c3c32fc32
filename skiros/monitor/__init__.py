"""The live web monitor: the running tree, the world model, the 3D scene, camera images, a
timeline, trace replay and control, on one page served by ``skiros monitor`` (see
``docs/monitor.md``).

Modules, one concept each: ``monitor`` (the whole, :class:`Monitor`), ``server`` (Starlette
routes and the websocket), ``hub`` (events in, coalesced batches out, per-page bounded queues),
``run_state`` (what a page shows), ``tree_state``, ``world_view``, ``timeline`` (its parts),
``images`` (the latest camera images, PNG on request), ``live_run`` (a task manager's runs on a
hub), ``replay`` (a trace indexed with keyframes), ``control`` (what a page may do),
``messages`` (what a page may send), ``exposure`` (address and token). The page's assets are in
``static/`` (plain JavaScript modules, three.js vendored).
"""

from skiros.monitor.monitor import Monitor

__all__ = ["Monitor"]
