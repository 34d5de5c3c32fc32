"""Fuzz target: goal sections (YAML data through :func:`~skiros.task.planning.goal.parse_goal`, then resolved
against the kitting lab and evaluated)."""

from __future__ import annotations

from fuzz.harness import Check, Target, fuzz, refused, text_of

PATH = "fuzz_goal.yaml"


def setup() -> Check:
    import yaml

    from skiros.task.planning.goal import goal_holds, parse_goal, resolve_goal
    from skiros.world import WorldModel
    from skiros.world.scene_io import scene_path

    wm = WorldModel.from_scene(str(scene_path("kitting_lab.ttl")))

    def check(data: bytes) -> None:
        text = text_of(data)
        if text is None:
            return
        try:
            section = yaml.safe_load(text)
        except (yaml.YAMLError, RecursionError):  # the YAML reader's job (fuzz.task_file), not the goal's
            return
        try:
            goal = parse_goal(section, path=PATH)
        except Exception as exc:
            refused(exc, PATH)
            return
        try:
            goal_holds(resolve_goal(goal, wm), wm)
        except Exception as exc:
            refused(exc)

    return check


TARGET = Target("goal", setup)

if __name__ == "__main__":
    fuzz(TARGET)
