"""Wait, log, and setting or clearing a relation: skills that touch only the clock and the world model."""

from __future__ import annotations

from skiros.skill import Outcome, Skill


class Wait(Skill):
    description = "http://skiros.dev/ontology/skills/common.owl#Wait"

    def on_start(self) -> None:
        self.until = self.clock.now() + float(self.params["duration"])

    def tick(self) -> Outcome:
        left = self.until - self.clock.now()
        duration = float(self.params["duration"])
        if left <= 0:
            return self.success(f"waited {duration:g} s")
        return self.running(f"{left:.2f} s left", progress=1.0 - left / duration if duration > 0 else 1.0)


class Log(Skill):
    description = "http://skiros.dev/ontology/skills/common.owl#Log"

    def tick(self) -> Outcome:
        self.log.info("%s", self.params["message"])
        return self.success(str(self.params["message"]))


class SetRelation(Skill):
    description = "http://skiros.dev/ontology/skills/common.owl#SetRelation"

    def tick(self) -> Outcome:
        with self.wm.transaction() as tx:
            tx.relate(self.params["subject"], self.params["relation"], self.params["object"])
        return self.success()


class ClearRelation(Skill):
    description = "http://skiros.dev/ontology/skills/common.owl#ClearRelation"

    def tick(self) -> Outcome:
        with self.wm.transaction() as tx:
            tx.unrelate(self.params["subject"], self.params["relation"], self.params["object"])
        return self.success()
