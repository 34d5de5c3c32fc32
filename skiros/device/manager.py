"""The device layer's plugin point: devices registered by name, found by name or kind.

Device plugins (``skiros_devices`` hook) build their devices for a world model — a
simulator builds its digital twin from it, a real driver connects to hardware — and the
manager hands them to the primitives. Nothing above the primitive layer sees a device.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, ClassVar

from skiros.core.errors import SkirosError

if TYPE_CHECKING:
    import pluggy

    from skiros.world.world_model import WorldModel


class Device:
    """Base class of devices: ``kind`` is arm, gripper, camera, base… and ``name`` is unique."""

    kind: ClassVar[str] = "device"

    def __init__(self, name: str) -> None:
        self.name = name

    def release(self) -> None:
        """Let go of the hardware or the simulator (not ``close``: a gripper closes its fingers)."""


class DeviceError(SkirosError, LookupError):
    """A device that is not there, or two with one name (also a ``LookupError``)."""


class DeviceManager:
    """The devices of one robot."""

    def __init__(self, devices: Iterable[Device] = ()) -> None:
        self._devices: dict[str, Device] = {}
        for device in devices:
            self.add(device)

    def add(self, device: Device) -> None:
        if not isinstance(device, Device):
            raise DeviceError(f"{device!r} is not a skiros Device")
        if device.name in self._devices:
            raise DeviceError(f"two devices are named '{device.name}'")
        self._devices[device.name] = device

    def load_plugins(self, pm: pluggy.PluginManager, wm: WorldModel) -> list[Device]:
        """Add the devices every plugin builds for ``wm`` (``skiros_devices`` hook)."""
        added = [d for devices in pm.hook.skiros_devices(wm=wm) for d in (devices or ())]
        for device in added:
            self.add(device)
        return added

    def get(self, name: str) -> Device:
        try:
            return self._devices[name]
        except KeyError:
            raise DeviceError(f"no device '{name}' (devices: {', '.join(sorted(self._devices)) or 'none'})") from None

    def of_kind(self, kind: str) -> list[Device]:
        return [d for d in self._devices.values() if d.kind == kind]

    def names(self) -> list[str]:
        return list(self._devices)

    def release(self) -> None:
        """Release every device."""
        for device in self._devices.values():
            device.release()
