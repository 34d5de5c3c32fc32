"""The ``skiros`` command line (typer + rich).

Every command exits with code 2 on bad input (a file that does not parse, unknown names,
broken invariants) after printing what is wrong and where.
"""

from __future__ import annotations

import sys

import typer
from rich.markup import escape

from skiros.cli import wm as wm_commands
from skiros.cli.bench import app as bench_app
from skiros.cli.common import EXIT_BAD_INPUT, err_console
from skiros.cli.demo import demo
from skiros.cli.plan_commands import pddl, plan
from skiros.cli.precompute import precompute
from skiros.cli.task_commands import run, skills, trace_app, tree
from skiros.cli.train_part import train_part
from skiros.cli.validate import validate
from skiros.world import WorldModelError

app = typer.Typer(
    name="skiros",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="skiros: a skill-based task framework for robots.",
)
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
    """Console-script entry point."""
    try:
        app(args=argv, prog_name="skiros")
    except WorldModelError as exc:
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        sys.exit(EXIT_BAD_INPUT)
    except KeyError as exc:  # unknown prefixes and names
        err_console.print(f"[red]error:[/red] {escape(str(exc.args[0] if exc.args else exc))}")
        sys.exit(EXIT_BAD_INPUT)
