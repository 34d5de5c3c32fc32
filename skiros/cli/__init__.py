"""The ``skiros`` command line (typer + rich).

Every command exits with code 2 on bad input (a file that does not parse, unknown names,
broken invariants: a :class:`~skiros.core.errors.SkirosError`) after printing what is wrong
and where. Any other exception is a bug: exit code 1 and one line saying so; ``--debug``
(or ``SKIROS_DEBUG=1``) prints the full traceback. Plugins add commands of their own through
the ``skiros_cli_commands`` hook (``skiros bench …``, ``skiros precompute``, …).
"""

from __future__ import annotations

import functools
import sys
import traceback
from collections.abc import Callable
from typing import Annotated, Any

import pluggy
import typer
from rich.markup import escape

from skiros.cli import new as new_commands
from skiros.cli import sim as sim_commands
from skiros.cli import skills_commands
from skiros.cli import wm as wm_commands
from skiros.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_INTERNAL_ERROR,
    ClickException,
    CliOptions,
    UsageError,
    err_console,
    warn,
)
from skiros.cli.demo import demo
from skiros.cli.launch_commands import launch
from skiros.cli.monitor import monitor
from skiros.cli.plan_commands import pddl, plan
from skiros.cli.plugin_commands import add_plugin_commands
from skiros.cli.task_commands import run, trace_app, tree
from skiros.cli.validate import validate
from skiros.core.errors import SkirosError
from skiros.plugins import plugin_manager


def _plugin_failed(name: str, exc: Exception) -> None:
    warn(
        f"plugin {name!r} failed to load ({type(exc).__name__}: {exc}); it is left out (its commands, skills "
        "and ontologies); tasks that use none of its skills run"
    )


def global_options(
    ctx: typer.Context,
    debug: Annotated[
        bool, typer.Option("--debug", help="Print the full traceback of an error (also: SKIROS_DEBUG=1).")
    ] = False,
) -> None:
    """The options before the command; ``--debug`` is read back by :func:`main` from the context object."""
    if debug:
        ctx.ensure_object(CliOptions).debug = True


def build_app(pm: pluggy.PluginManager | None = None, *, warn: Callable[[str], None] = warn) -> typer.Typer:
    """The ``skiros`` command line: the built-in commands, then those the plugins of ``pm``
    contribute (default: every installed plugin; one that fails to load is warned about).
    ``warn`` receives what was left out and why."""
    app = typer.Typer(
        name="skiros",
        no_args_is_help=True,
        pretty_exceptions_enable=False,
        help="skiros: a skill-based task framework for robots.",
    )
    app.callback()(global_options)
    app.add_typer(wm_commands.app, name="wm")
    app.add_typer(sim_commands.app, name="sim")
    app.add_typer(trace_app, name="trace")
    app.add_typer(new_commands.app, name="new")
    app.command("validate")(validate)
    app.command("run")(run)
    app.add_typer(skills_commands.app, name="skills")
    app.command("tree")(tree)
    app.command("demo")(demo)
    app.command("plan")(plan)
    app.command("pddl")(pddl)
    app.command("monitor")(monitor)
    app.command("launch")(launch)
    add_plugin_commands(app, pm if pm is not None else plugin_manager(on_error=_plugin_failed), warn)
    return app


@functools.cache
def cli_app() -> typer.Typer:
    """The command line of the installed plugins, built on first use — not when ``skiros.cli`` is
    imported, since the module of a plugin's commands may itself import ``skiros.cli.common``."""
    return build_app()


def __getattr__(name: str) -> Any:
    """``skiros.cli.app``: :func:`cli_app`'s command line."""
    if name == "app":
        return cli_app()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point: runs a command; maps bad input to exit code 2 and a bug to
    exit code 1 with one line (the traceback only with ``--debug``).

    Bad input is a :class:`~skiros.core.errors.SkirosError`, a bad argument or option (click's
    usage errors: an unknown option, a value out of range, an output file that exists) or a
    file the system refuses to read or write (``OSError``): each is one ``error:`` line."""
    options = CliOptions.from_env()
    try:
        code = cli_app()(args=argv, prog_name="skiros", obj=options, standalone_mode=False)
    except UsageError as exc:
        _debug(options, exc)
        if type(exc).__name__ == "NoArgsIsHelpError":  # the help was printed: a group named without a command
            sys.exit(EXIT_BAD_INPUT)
        hint = f"\n  (see: {exc.ctx.command_path} --help)" if exc.ctx is not None else ""
        err_console.print(f"[red]error:[/red] {escape(_sentence(exc.format_message()))}{escape(hint)}")
        sys.exit(EXIT_BAD_INPUT)
    except ClickException as exc:
        _debug(options, exc)
        err_console.print(f"[red]error:[/red] {escape(_sentence(exc.format_message()))}")
        sys.exit(EXIT_BAD_INPUT)
    except typer.Abort:
        err_console.print("[red]aborted[/red]")
        sys.exit(130)
    except SkirosError as exc:
        _debug(options, exc)
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        sys.exit(EXIT_BAD_INPUT)
    except OSError as exc:  # a file the system refuses: permissions, a full disk, a path that is not there
        _debug(options, exc)
        where = f"{exc.filename}: " if exc.filename else ""
        err_console.print(f"[red]error:[/red] {escape(where)}{escape(exc.strerror or str(exc))}")
        sys.exit(EXIT_BAD_INPUT)
    except Exception as exc:
        _debug(options, exc)
        err_console.print(
            f"[red]internal error (this is a bug):[/red] {escape(type(exc).__name__)}: {escape(str(exc))}"
            + ("" if options.debug else "; run with --debug for the traceback")
        )
        sys.exit(EXIT_INTERNAL_ERROR)
    if isinstance(code, int) and code:
        sys.exit(code)


def _debug(options: CliOptions, exc: BaseException) -> None:
    if options.debug:
        traceback.print_exception(exc)


def _sentence(message: str) -> str:
    """click's ``Invalid value for '--depth': ...`` as a sentence that starts in lower case."""
    return message[:1].lower() + message[1:] if message[:2] != message[:2].upper() else message
