"""Plugin points of skiros (pluggy hook specifications) and the plugin manager factory.

Plugin libraries — the skill, primitive, device and benchmark libraries of this distribution,
and any third-party package — register a module under the ``skiros`` entry-point group;
the module defines functions marked ``@hookimpl`` with the names below.
"""

from __future__ import annotations

import importlib.metadata
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import pluggy

from skiros.world.reasoner import Reasoner

if TYPE_CHECKING:
    # Type-only: the hook specifications name what each layer contributes, but importing this
    # module (every plugin library does, for ``hookimpl``) loads none of those layers.
    import typer

    from skiros.device.manager import Device
    from skiros.device.simulation import SimulatorFactory
    from skiros.primitive.manager import Primitive
    from skiros.skill.skill import CompoundSkill, Skill
    from skiros.world.world_model import WorldModel

PROJECT = "skiros"
ENTRY_POINT_GROUP = "skiros"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@dataclass(frozen=True)
class CliCommand:
    """A command a plugin adds to the ``skiros`` command line (see ``skiros_cli_commands``).

    ``command`` is either a ``typer.Typer`` — a group, ``skiros NAME SUBCOMMAND …``, whose help is
    the group's — or a function typer turns into one command, ``skiros NAME …``, whose docstring is
    its help and whose annotated parameters are its arguments and options.
    """

    name: str
    command: typer.Typer | Callable[..., Any]


class SkirosHookSpecs:
    """What a plugin may contribute."""

    @hookspec
    def skiros_ontology_dirs(self) -> list[str | os.PathLike[str]]:
        """Folders with ontology files that scenes may import by IRI."""

    @hookspec
    def skiros_ontology_files(self) -> list[str | os.PathLike[str]]:
        """Ontology files loaded into every world built with the plugins (skill descriptions)."""

    @hookspec
    def skiros_mesh_dirs(self) -> list[str | os.PathLike[str]]:
        """Folders where relative ``skiros:meshUri`` values are found (the monitor serves them)."""

    @hookspec
    def skiros_reasoners(self) -> list[Reasoner]:
        """Discrete reasoners to attach to every world model."""

    @hookspec
    def skiros_primitives(self) -> list[type[Primitive]]:
        """Primitive classes (``skiros.primitive.manager.Primitive`` subclasses)."""

    @hookspec
    def skiros_devices(self, wm: WorldModel) -> list[Device]:
        """Devices (``skiros.device.manager.Device`` instances) built for the world model ``wm``."""

    @hookspec
    def skiros_simulators(self) -> dict[str, SimulatorFactory]:
        """Simulator backends by name (``{"pybullet": SimulatorFactory(...)}``, see
        :mod:`skiros.device.simulation`) that a task file's ``simulation: {backend: NAME}`` may
        choose."""

    @hookspec
    def skiros_skills(self) -> list[type[Skill] | type[CompoundSkill]]:
        """Skill implementations (``Skill`` / ``CompoundSkill`` subclasses). A class attribute
        ``subsystem = "arm"`` restricts one to the skill manager of that subsystem."""

    @hookspec
    def skiros_cli_commands(self) -> list[CliCommand]:
        """Commands for the ``skiros`` command line. A command whose name is taken (by a built-in
        command or an earlier plugin) is left out with a warning. Import heavy modules inside the
        commands, not at the top of the module that defines them: ``skiros --help`` loads them all."""


def plugin_manager(
    *,
    entry_points: bool = True,
    plugins: Iterable[object] = (),
    on_error: Callable[[str, Exception], None] | None = None,
) -> pluggy.PluginManager:
    """A fresh plugin manager: hook specs, entry-point plugins (unless disabled) and ``plugins``.

    Each call builds a new one, so two robots in one process can load different plugins. A plugin
    whose module fails to import raises, unless ``on_error`` is given: then it is called with the
    entry point's name and the exception, and the other plugins load (the command line warns).
    """
    pm = pluggy.PluginManager(PROJECT)
    pm.add_hookspecs(SkirosHookSpecs)
    if entry_points:
        _load_entry_points(pm, on_error)
    for plugin in plugins:
        pm.register(plugin)
    return pm


def _load_entry_points(pm: pluggy.PluginManager, on_error: Callable[[str, Exception], None] | None) -> None:
    """Register the module of every ``skiros`` entry point (as pluggy's ``load_setuptools_entrypoints``
    does), each on its own, so one broken plugin need not stop the others."""
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        if pm.has_plugin(ep.name) or pm.is_blocked(ep.name):
            continue
        try:
            plugin = ep.load()
        except Exception as exc:
            if on_error is None:
                raise
            on_error(ep.name, exc)
            continue
        pm.register(plugin, name=ep.name)


#: the cheap hooks every command reads (folders, files, reasoners); the skills, primitives and
#: simulators hooks import their plugin's heavy modules and are read where they are used
CONTRIBUTION_HOOKS = ("skiros_ontology_dirs", "skiros_ontology_files", "skiros_mesh_dirs", "skiros_reasoners")

#: ``on_error(plugin name, exception)``: a plugin that cannot be used, and why
OnError = Callable[[str, Exception], None]


def contributions(pm: pluggy.PluginManager, hook: str, on_error: OnError | None = None) -> list[tuple[str, Any]]:
    """Each plugin's answer to the argument-less ``hook``, as ``(plugin name, answer)``. A plugin
    whose hook raises raises, unless ``on_error`` is given: then it is told, the plugin is
    unregistered (nothing of it is used any more), and the others answer."""
    found = []
    for impl in getattr(pm.hook, hook).get_hookimpls():
        name = impl.plugin_name
        try:
            found.append((name, impl.function()))
        except Exception as exc:
            if on_error is None:
                raise
            on_error(name, exc)
            pm.unregister(name=name)
    return found


def drop_broken(pm: pluggy.PluginManager, on_error: OnError) -> pluggy.PluginManager:
    """``pm`` without the plugins that cannot be used — one of the :data:`CONTRIBUTION_HOOKS` that
    raises, an ontology file that does not parse — each reported to ``on_error`` and
    unregistered, so that a broken plugin costs its own skills and commands, not every command.
    (A plugin whose module does not import is :func:`plugin_manager`'s ``on_error``; a skills hook
    that raises or a skill description a skill manager refuses is
    :meth:`SkillManager.load_plugins <skiros.skill.SkillManager.load_plugins>`'.)"""
    from skiros.world.rdf_io import read_rdf

    for hook in CONTRIBUTION_HOOKS:
        contributions(pm, hook, on_error)
    for name, files in contributions(pm, "skiros_ontology_files", on_error):
        for file in files or ():
            try:
                read_rdf(file)
            except Exception as exc:  # a ParseError naming the file and line, or a file that is not there
                on_error(name, exc)
                pm.unregister(name=name)
                break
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


def mesh_dirs(pm: pluggy.PluginManager) -> list[str]:
    """Every mesh folder the plugins contribute."""
    return [str(d) for dirs in pm.hook.skiros_mesh_dirs() for d in (dirs or ())]
