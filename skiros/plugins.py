"""Plugin points of skiros (pluggy hook specifications) and the plugin manager factory.

Plugin libraries — ``skills``, ``primitives``, ``devices`` of this distribution, and any
third-party package — register a module under the ``skiros`` entry-point group;
the module defines functions marked ``@hookimpl`` with the names below.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from typing import Any

import pluggy

from skiros.world.reasoner import Reasoner

PROJECT = "skiros"
ENTRY_POINT_GROUP = "skiros"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


class SkirosHookSpecs:
    """What a plugin may contribute."""

    @hookspec
    def skiros_ontology_dirs(self) -> list[str | os.PathLike[str]]:
        """Folders with ontology files that scenes may import by IRI."""

    @hookspec
    def skiros_ontology_files(self) -> list[str | os.PathLike[str]]:
        """Ontology files loaded into every world built with the plugins (skill descriptions)."""

    @hookspec
    def skiros_reasoners(self) -> list[Reasoner]:
        """Discrete reasoners to attach to every world model."""

    @hookspec
    def skiros_primitives(self) -> list[type]:
        """Primitive classes (``skiros.primitive.manager.Primitive`` subclasses)."""

    @hookspec
    def skiros_devices(self, wm: Any) -> list[Any]:
        """Devices (``skiros.device.manager.Device`` instances) built for the world model ``wm``."""

    @hookspec
    def skiros_simulators(self) -> dict[str, Any]:
        """Simulator backends by name (``{"pybullet": SimulatorFactory(...)}``, see
        :mod:`skiros.device.simulation`) that a task file's ``simulation: {backend: NAME}`` may
        choose. Typed ``Any`` here so that a plugin importing this module does not import the
        device layer (skills must not)."""

    @hookspec
    def skiros_skills(self) -> list[type]:
        """Skill implementations (``Skill`` / ``CompoundSkill`` subclasses). A class attribute
        ``subsystem = "arm"`` restricts one to the skill manager of that subsystem."""


def plugin_manager(*, entry_points: bool = True, plugins: Iterable[Any] = ()) -> pluggy.PluginManager:
    """A fresh plugin manager: hook specs, entry-point plugins (unless disabled) and ``plugins``.

    Each call builds a new one, so two robots in one process can load different plugins.
    """
    pm = pluggy.PluginManager(PROJECT)
    pm.add_hookspecs(SkirosHookSpecs)
    if entry_points:
        pm.load_setuptools_entrypoints(ENTRY_POINT_GROUP)
    for plugin in plugins:
        pm.register(plugin)
    return pm


def ontology_dirs(pm: pluggy.PluginManager) -> list[str]:
    """Every ontology folder the plugins contribute."""
    return [str(d) for dirs in pm.hook.skiros_ontology_dirs() for d in (dirs or ())]


def ontology_files(pm: pluggy.PluginManager) -> list[str]:
    """Every ontology file the plugins ask to load."""
    return [str(f) for files in pm.hook.skiros_ontology_files() for f in (files or ())]


def reasoners(pm: pluggy.PluginManager) -> list[Reasoner]:
    """Every reasoner the plugins contribute."""
    return [r for rs in pm.hook.skiros_reasoners() for r in (rs or ())]
