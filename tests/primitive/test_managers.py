"""Primitive and device managers load plugins the same way skill managers do."""

from __future__ import annotations

import pytest

from skiros.device import Device, DeviceError, DeviceManager
from skiros.plugins import hookimpl, plugin_manager
from skiros.primitive import Primitive, PrimitiveError, PrimitiveManager
from skiros.skill import Outcome, SimClock, Skill, SkillManager, skill
from skiros.world import WorldModel
from tests.conftest import KITTING_LAB


class FakeGripper(Device):
    kind = "gripper"

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.closed = False


class CloseGripper(Primitive):
    name = "close_gripper"

    def __call__(self) -> bool:
        gripper = self.devices.of_kind("gripper")[0]
        gripper.closed = True
        return gripper.closed


class GripperPlugin:
    @hookimpl
    def skiros_devices(self, wm):
        return [FakeGripper(wm.ns.compact(wm.instances_of("skiros:Gripper")[0]))]

    @hookimpl
    def skiros_primitives(self):
        return [CloseGripper]


def test_devices_and_primitives_come_from_plugins(lab: WorldModel) -> None:
    pm = plugin_manager(entry_points=False, plugins=[GripperPlugin()])
    devices = DeviceManager()
    devices.load_plugins(pm, lab)
    primitives = PrimitiveManager(devices)
    primitives.load_plugins(pm)
    assert devices.names() == [":gripper"] and primitives.names() == ["close_gripper"]
    assert primitives.get("close_gripper")() is True and devices.get(":gripper").closed
    assert primitives.get("close_gripper") is primitives.get("close_gripper")


def test_unknown_names_are_reported() -> None:
    with pytest.raises(PrimitiveError, match=r"no primitive 'move'.*close_gripper"):
        PrimitiveManager(primitives=[CloseGripper]).get("move")
    with pytest.raises(DeviceError, match="two devices are named 'g'"):
        DeviceManager([FakeGripper("g"), FakeGripper("g")])
    with pytest.raises(DeviceError, match="no device 'arm'"):
        DeviceManager().get("arm")


def test_skills_reach_devices_only_through_primitives() -> None:
    """A skill asks its context for a primitive by name; the primitive drives the device."""
    from skills.common import ONTOLOGY

    wm = WorldModel.from_scene(str(KITTING_LAB), ontologies=[ONTOLOGY])
    gripper = FakeGripper(":gripper")
    primitives = PrimitiveManager(DeviceManager([gripper]), [CloseGripper])

    class CloseViaPrimitive(Skill):
        description = "http://skiros.dev/ontology/skills/common.owl#Wait"

        def tick(self) -> Outcome:
            ok = self.ctx.primitives.get("close_gripper")()
            return self.success("closed") if ok else self.failure("gripper did not close")

    manager = SkillManager(wm, clock=SimClock(), primitives=primitives)
    manager.load([CloseViaPrimitive])
    assert manager.run(skill("common:Wait")).status.value == "success"
    assert gripper.closed


def test_the_run_s_seed_reaches_every_primitive() -> None:
    """A seeded run's primitives know it, to search reproducibly (bounded by iterations)."""
    assert PrimitiveManager(primitives=[CloseGripper], seed=7).get("close_gripper").seed == 7
    assert PrimitiveManager(primitives=[CloseGripper]).get("close_gripper").seed is None
