"""The ``skiros`` command line (typer + rich).

Every command exits with code 2 on bad input (a file that does not parse, unknown names,
broken invariants: a :class:`~skiros.core.errors.SkirosError`) after printing what is wrong
and where. Any other exception is a bug: exit code 1 and one line saying so; ``--debug``
(or ``SKIROS_DEBUG=1``) prints the full traceback.
"""

from __future__ import annotations

import sys
import traceback
from typing import Annotated

import typer
from rich.markup import escape

from skiros.cli import wm as wm_commands
from skiros.cli.bench import app as bench_app
from skiros.cli.common import EXIT_BAD_INPUT, EXIT_INTERNAL_ERROR, CliOptions, err_console
from skiros.cli.demo import demo
from skiros.cli.plan_commands import pddl, plan
from skiros.cli.precompute import precompute
from skiros.cli.task_commands import run, skills, trace_app, tree
from skiros.cli.train_part import train_part
from skiros.cli.validate import validate
from skiros.core.errors import SkirosError

app = typer.Typer(
    name="skiros",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="skiros: a skill-based task framework for robots.",
)


@app.callback()
def global_options(
    ctx: typer.Context,
    debug: Annotated[
        bool, typer.Option("--debug", help="Print the full traceback of an error (also: SKIROS_DEBUG=1).")
    ] = False,
) -> None:
    """The options before the command; ``--debug`` is read back by :func:`main` from the context object."""
    if debug:
        ctx.ensure_object(CliOptions).debug = True


app.add_typer(wm_commands.app, name="wm")
app.add_typer(bench_app, name="bench")
app.add_typer(trace_app, name="trace")
app.command("validate")(validate)
app.command("run")(run)
app.command("skills")(skills)
app.command("tree")(tree)
app.command("demo")(demo)
app.command("precompute")(precompute)
app.command("plan")(plan)
app.command("pddl")(pddl)
app.command("train-part")(train_part)


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point: runs a command; maps bad input to exit code 2 and a bug to
    exit code 1 with one line (the traceback only with ``--debug``)."""
    options = CliOptions.from_env()
    try:
        app(args=argv, prog_name="skiros", obj=options)
    except SkirosError as exc:
        if options.debug:
            traceback.print_exception(exc)
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        sys.exit(EXIT_BAD_INPUT)
    except Exception as exc:
        if options.debug:
            traceback.print_exception(exc)
        err_console.print(
            f"[red]internal error (this is a bug):[/red] {escape(type(exc).__name__)}: {escape(str(exc))}"
            + ("" if options.debug else "; run with --debug for the traceback")
        )
        sys.exit(EXIT_INTERNAL_ERROR)
