"""``skiros launch DEPLOYMENT.yaml``: start the processes of a deployment (see docs/fleet.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from skiros.cli.common import console, err_console


def launch(
    deployment_file: Annotated[Path, typer.Argument(help="A deployment file (YAML, see docs/fleet.md).")],
    check: Annotated[
        bool, typer.Option("--check", help="Check the file, its files and its ports; start nothing.")
    ] = False,
) -> None:
    """Start a deployment's processes (world-model server, simulation, skill managers, tasks, monitor),
    show their output prefixed and coloured, and stop them all when the tasks end, one dies, or on Ctrl-C.

    Exit code 0 when every task succeeded, 1 when one failed or a component died (its name is printed),
    2 on a bad deployment file (nothing started), 130 after Ctrl-C."""
    from skiros.remote.deployment import COMPONENT_KINDS, load_deployment
    from skiros.remote.launch import Launcher

    deployment = load_deployment(deployment_file)
    if check:
        for c in deployment.components:
            console.print(f"{escape(c.name)}: {escape(c.kind)} — {escape(COMPONENT_KINDS[c.kind].description)}")
        console.print(
            f"{escape(str(deployment_file))}: {len(deployment.components)} components, world {deployment.world}"
        )
        return
    width = max(len(c.name) for c in deployment.components)

    def echo(name: str, colour: str, line: str) -> None:
        console.print(f"[{colour}]{escape(name):>{width}} |[/{colour}] {escape(line)}", soft_wrap=True, highlight=False)

    def say(line: str) -> None:
        console.print(f"[bold]{'launch':>{width}} |[/bold] {escape(line)}", soft_wrap=True)

    result = Launcher(deployment, echo=echo, say=say).run()
    if result.code == 0:
        say(result.message)
    else:
        err_console.print(f"[red]launch:[/red] {escape(result.message)}", soft_wrap=True)
        raise typer.Exit(result.code)
