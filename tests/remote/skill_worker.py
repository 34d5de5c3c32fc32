"""A served skill manager in its own process, with the skills plugin only.

A real process running the real :class:`~skiros.remote.skill_server.SkillServer`, as ``skiros skills
serve`` does; it loads only the ``skills`` plugin (``skiros skills serve`` loads every installed
plugin, primitives and simulators included), so a test starts one in a second or two::

    python -m tests.remote.skill_worker --wm zenoh://127.0.0.1:PORT/WORLD --robot :robot --subsystem arm
"""

from __future__ import annotations

import argparse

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
    args = parser.parse_args()
    pm = plugin_manager(entry_points=False, plugins=[skills.plugin])
    served = open_served_manager(args.robot, args.subsystem, wm_url=args.wm, rate=args.rate, lease_ms=args.lease, pm=pm)
    serve_skills(served, say=lambda line: print(line, flush=True))


if __name__ == "__main__":
    main()
