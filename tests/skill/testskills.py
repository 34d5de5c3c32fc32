"""Skill implementations for the skill-layer tests, driven by a :class:`Script`.

Each test gets its own script (no state shared between tests): it says what each run of a
tagged skill returns, tick by tick, and records what the framework called. A plan is a
string of letters, one per tick, the last one repeating: ``S`` success, ``F`` failure,
``R`` running, ``X`` raise. ``script.plan("a", "F", "S")`` makes the first run of ``a``
fail and every later run succeed.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from skiros.skill import CompoundSkill, Outcome, Skill, SkillResult, sequence, skill
from skiros.skill.tree_spec import Node

ONTOLOGY = Path(__file__).with_name("testskills.owl")
T = "http://skiros.dev/ontology/tests/skills.owl#"


@dataclass
class Script:
    """Plans per tag and a log of ``(tag, event)``: start, tick, end:<kind>, preempt."""

    plans: dict[str, list[str]] = field(default_factory=dict)
    runs: Counter[str] = field(default_factory=Counter)
    ticks: Counter[str] = field(default_factory=Counter)
    events: list[tuple[str, str]] = field(default_factory=list)
    results: dict[str, list[SkillResult]] = field(default_factory=dict)
    #: called on every tick with (tag, tick number in this run): lets a test change the world
    on_tick: Any = None

    def plan(self, tag: str, *runs: str) -> None:
        self.plans[tag] = list(runs)

    def begin(self, tag: str) -> str:
        plans = self.plans.get(tag, ["S"])
        n = self.runs[tag]
        self.runs[tag] += 1
        return plans[min(n, len(plans) - 1)]

    def of(self, tag: str) -> list[str]:
        """The events of one tag, in order."""
        return [event for t, event in self.events if t == tag]


class ScriptedBase(Skill):
    """The behaviour shared by the scripted skills (subclasses name a description)."""

    script: ClassVar[Script]

    def on_start(self) -> None:
        self.tag = str(self.params["tag"])
        self.steps = self.script.begin(self.tag)
        self.i = 0
        self.script.events.append((self.tag, "start"))

    def tick(self) -> Outcome:
        script = self.script
        script.ticks[self.tag] += 1
        script.events.append((self.tag, "tick"))
        if script.on_tick is not None:
            script.on_tick(self.tag, self.i)
        letter = self.steps[min(self.i, len(self.steps) - 1)]
        self.i += 1
        if letter == "S":
            return self.success(f"{self.tag} done")
        if letter == "F":
            return self.failure(f"{self.tag} could not")
        if letter == "X":
            raise RuntimeError(f"{self.tag} exploded")
        return self.running(f"{self.tag} working", progress=min(1.0, self.i / 10))

    def on_end(self, result: SkillResult) -> None:
        self.script.events.append((self.tag, f"end:{result.kind.value if result.kind else 'success'}"))
        self.script.results.setdefault(self.tag, []).append(result)

    def on_preempt(self) -> None:
        self.script.events.append((self.tag, "preempt"))


def make_skills(script: Script) -> list[type[Skill] | type[CompoundSkill]]:
    """The test skills, bound to ``script``."""

    class Scripted(ScriptedBase):
        description = T + "Scripted"

    class Guarded(ScriptedBase):
        description = T + "Guarded"

    class Sleepy(ScriptedBase):
        """Each tick sleeps 0.1 s in a worker thread: ``blocking = True``."""

        description = T + "Sleepy"
        blocking = True

        def tick(self) -> Outcome:
            time.sleep(0.1)
            return super().tick()

    class SleepyGuarded(Sleepy):
        description = T + "SleepyGuarded"

    class Lazy(Skill):
        description = T + "Lazy"

        def tick(self) -> Outcome:
            return self.success("done (not really)")

    class PickRed(Skill):
        description = T + "PickRed"

        def tick(self) -> Outcome:
            script.events.append(("pick_red", str(self.params["object"])))
            return self.success()

    class NeedsNote(Skill):
        description = T + "NeedsNote"

    class Fetch(CompoundSkill):
        description = T + "Fetch"

        def expand(self) -> Node:
            """Pick, wait ``pause`` seconds (if any), place; the children share the compound's keys."""
            pick = skill("common:WmPick", remap={"gripper": "gripper", "object": "object", "location": "location"})
            place = skill("common:WmPlace", remap={"gripper": "gripper", "object": "object", "target": "target"})
            pause = float(self.params.get("pause") or 0.0)
            if pause > 0:
                return sequence(pick, skill("common:Wait", duration=pause), place)
            return sequence(pick, place)

    class Loop(CompoundSkill):
        description = T + "Loop"

        def expand(self) -> Node:
            return sequence(skill(T + "Loop"))

    for cls in (Scripted, Guarded, Sleepy, SleepyGuarded):
        cls.script = script
    return [Scripted, Guarded, Sleepy, SleepyGuarded, Lazy, PickRed, NeedsNote, Fetch, Loop]
