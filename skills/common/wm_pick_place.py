"""Pick and place that change only the world model: for tests, planning and dry runs."""

from __future__ import annotations

from skiros.skill import Outcome, Skill


class WmPick(Skill):
    description = "http://skiros.dev/ontology/skills/common.owl#WmPick"

    def tick(self) -> Outcome:
        with self.wm.transaction() as tx:
            tx.reparent(self.params["object"], self.params["gripper"])
        return self.success(f"picked {self.wm.ns.compact(self.params['object'])}")


class WmPlace(Skill):
    description = "http://skiros.dev/ontology/skills/common.owl#WmPlace"

    def tick(self) -> Outcome:
        with self.wm.transaction() as tx:
            tx.reparent(self.params["object"], self.params["target"])
        return self.success(
            f"placed {self.wm.ns.compact(self.params['object'])} in {self.wm.ns.compact(self.params['target'])}"
        )
