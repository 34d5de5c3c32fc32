"""A served skill manager in its own process, with the skills plugin only (and the primitives with ``--sim``).

A real process running the real :class:`~skiros.remote.skill_server.SkillServer`, as ``skiros skills
serve`` does; it loads only the ``skills`` plugin (``skiros skills serve`` loads every installed
plugin, primitives and simulators included), so a test starts one in a second or two::

    python -m tests.remote.skill_worker --wm zenoh://127.0.0.1:PORT/WORLD --robot :robot --subsystem arm

With ``--sim zenoh://…`` it drives the devices of a simulation served by ``skiros sim serve`` (the
``primitives`` plugin loaded too); ``--task`` names the task file whose robot and scene it checks.
"""

from __future__ import annotations

import argparse

import primitives.plugin
import skills.plugin
from skiros.plugins import plugin_manager
from skiros.remote.skills_serve import open_served_manager, serve_skills


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--wm", required=True)
    parser.add_argument("--robot", required=True)
    parser.add_argument("--subsystem", required=True)
    parser.add_argument("--rate", type=float, default=50.0)
    parser.add_argument("--lease", type=int, default=800)
    parser.add_argument("--sim")
    parser.add_argument("--task")
    parser.add_argument("--trace")
    args = parser.parse_args()
    plugins = [skills.plugin, primitives.plugin] if args.sim else [skills.plugin]
    pm = plugin_manager(entry_points=False, plugins=plugins)
    served = open_served_manager(
        args.robot,
        args.subsystem,
        wm_url=args.wm,
        task_or_scene=args.task,
        sim_url=args.sim,
        rate=args.rate,
        lease_ms=args.lease,
        timeout=10.0,
        pm=pm,
        trace=args.trace,
    )
    serve_skills(served, say=lambda line: print(line, flush=True))


if __name__ == "__main__":
    main()
