"""The primitive layer's plugin point: motion primitives and services, by name.

A primitive changes only the robot's own state (through devices) or computes something
(a service); it never writes the world model — skills do that with what primitives
return. Primitive plugins (``skiros_primitives`` hook) offer classes; the manager makes
one instance of each, bound to the robot's devices, when it is first asked for.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, ClassVar

from skiros.device.manager import DeviceManager
from skiros.primitive.errors import PrimitiveError
from skiros.primitive.feed import PrimitiveFeed

if TYPE_CHECKING:
    import pluggy


class Primitive:
    """Base class of primitives; ``name`` is how skills ask for it (``ctx.primitives.get(name)``).

    ``feed`` is where a primitive publishes what it saw and asked (camera images, operator
    dialogs) for monitors: set by the manager that made it, None for one made by hand."""

    name: ClassVar[str] = ""
    feed: PrimitiveFeed | None = None
    #: the seed of a reproducible run, or None: a primitive that searches at random (a sampling
    #: motion planner) then bounds its search by iterations, not by wall-clock time, so that the
    #: same seed gives the same result in any process, on a loaded machine as on an idle one
    seed: int | None = None

    def __init__(self, devices: DeviceManager) -> None:
        self.devices = devices


class PrimitiveManager:
    """The primitives of one robot, over its devices."""

    def __init__(
        self,
        devices: DeviceManager | None = None,
        primitives: Iterable[type[Primitive]] = (),
        *,
        seed: int | None = None,
    ) -> None:
        """``seed``: the run's seed, handed to every primitive (:attr:`Primitive.seed`)."""
        self.devices = devices or DeviceManager()
        self.seed = seed
        #: what this robot's primitives saw and asked (see :mod:`skiros.primitive.feed`)
        self.feed = PrimitiveFeed()
        self._classes: dict[str, type[Primitive]] = {}
        self._instances: dict[str, Primitive] = {}
        self.load(primitives)

    def load(self, classes: Iterable[type[Primitive]]) -> None:
        for cls in classes:
            if not (isinstance(cls, type) and issubclass(cls, Primitive)) or not cls.name:
                raise PrimitiveError(f"{cls!r} is not a Primitive subclass with a name")
            if cls.name in self._classes and self._classes[cls.name] is not cls:
                raise PrimitiveError(
                    f"two primitives are named '{cls.name}': {self._classes[cls.name].__qualname__} and {cls.__qualname__}"
                )
            self._classes[cls.name] = cls

    def load_plugins(self, pm: pluggy.PluginManager) -> None:
        """Add the primitives every plugin offers (``skiros_primitives`` hook)."""
        self.load(cls for classes in pm.hook.skiros_primitives() for cls in (classes or ()))

    def get(self, name: str) -> Primitive:
        instance = self._instances.get(name)
        if instance is None:
            cls = self._classes.get(name)
            if cls is None:
                raise PrimitiveError(
                    f"no primitive '{name}' (primitives: {', '.join(sorted(self._classes)) or 'none'})"
                )
            instance = self._instances[name] = cls(self.devices)
            instance.feed = self.feed
            instance.seed = self.seed
        return instance

    def names(self) -> list[str]:
        return list(self._classes)
