"""The commands plugins contribute to ``skiros`` (the ``skiros_cli_commands`` hook).

A broken plugin costs its own commands, not the command line: a plugin whose module fails to
import, whose hook raises, or that offers something that is not a :class:`~skiros.plugins.CliCommand`
(or a name already taken) is left out with a warning on stderr, and every other command works.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import pluggy
import typer

from skiros.plugins import CliCommand


def command_names(app: typer.Typer) -> set[str]:
    """The names of the commands and groups registered on ``app``."""
    names = {info.name for info in app.registered_groups if info.name}
    for info in app.registered_commands:
        if info.name:
            names.add(info.name)
        elif info.callback is not None:
            names.add(info.callback.__name__.replace("_", "-"))
    return names


def add_plugin_commands(app: typer.Typer, pm: pluggy.PluginManager, warn: Callable[[str], None]) -> list[str]:
    """Add every plugin's commands to ``app`` (in the order the plugins registered); returns their names."""
    taken = command_names(app)
    added: list[str] = []
    for impl in pm.hook.skiros_cli_commands.get_hookimpls():
        plugin = impl.plugin_name
        try:
            found = impl.function() or ()
            if not isinstance(found, Iterable):
                raise TypeError(f"it returned {type(found).__name__}, not a list of CliCommand")
            commands = list(found)
        except Exception as exc:  # a plugin's bug must not take the other commands down
            warn(f"plugin {plugin!r}: its commands failed to load ({type(exc).__name__}: {exc}); they are left out")
            continue
        for command in commands:
            problem = _problem(command, taken)
            if problem is not None:
                warn(f"plugin {plugin!r}: {problem}; left out")
                continue
            assert isinstance(command, CliCommand)  # _problem refuses anything else
            if isinstance(command.command, typer.Typer):
                app.add_typer(command.command, name=command.name)
            else:
                app.command(command.name)(command.command)
            taken.add(command.name)
            added.append(command.name)
    return added


def _problem(command: object, taken: set[str]) -> str | None:
    """Why ``command`` cannot be added, or None."""
    if not isinstance(command, CliCommand):
        return f"{command!r} is not a skiros.plugins.CliCommand"
    if command.name in taken:
        return f"command {command.name!r} is taken by another command"
    if not (isinstance(command.command, typer.Typer) or callable(command.command)):
        return f"command {command.name!r} is neither a typer.Typer nor a function"
    return None
