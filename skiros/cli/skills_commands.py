"""``skiros skills`` (list the skills) and ``skiros skills serve`` (a skill manager for other processes)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from skiros.cli.common import console, new_output_file, positive
from skiros.cli.task_commands import skills

app = typer.Typer(invoke_without_command=True, help="The skills the plugins offer; serve a skill manager.")
app.callback(invoke_without_command=True)(skills)


@app.command("serve")
def serve(
    robot: Annotated[
        str | None, typer.Option(help="The robot the manager belongs to (e.g. ':robot'; default: the task file's).")
    ] = None,
    subsystem: Annotated[
        str | None, typer.Option(help="Its subsystem: arm, base… (default: the task file's, else 'robot').")
    ] = None,
    wm: Annotated[
        str | None,
        typer.Option(
            "--wm",
            help="The world served at zenoh://HOST:PORT/WORLD (default: world of --task-or-scene on 127.0.0.1:7447).",
        ),
    ] = None,
    task_or_scene: Annotated[
        str | None,
        typer.Option(
            "--task-or-scene",
            help="A task file whose simulation: section gives this manager its devices (and robot, subsystem, rate), or a scene naming the world.",
        ),
    ] = None,
    sim: Annotated[
        str | None, typer.Option("--sim", help="The devices of a simulation served at zenoh://… (skiros sim serve).")
    ] = None,
    rate: Annotated[
        float | None, typer.Option(callback=positive, help="Ticks per second (default: the task file's, else 50).")
    ] = None,
    lease: Annotated[
        int, typer.Option(min=1, help="Zenoh lease in ms: a manager silent this long (a cut network) counts as lost.")
    ] = 800,
    timeout: Annotated[
        float, typer.Option(callback=positive, help="Seconds every request to the world-model server may take.")
    ] = 2.0,
    seed: Annotated[int | None, typer.Option(min=0, help="Seed of a simulation built here.")] = None,
    trace: Annotated[
        Path | None,
        typer.Option(
            callback=new_output_file,
            help="Write a trace of every skill this manager runs (the sub-skills of compound ones too) to FILE.",
        ),
    ] = None,
    offer: Annotated[
        str | None,
        typer.Option(
            help="The skills it offers, comma-separated (e.g. ks:FetchPart,ks:PlacePart; default: every skill it has). "
            "It still has the others, for the compound skills it runs."
        ),
    ] = None,
) -> None:
    """Run a skill manager in this process and serve its skills to task managers over Zenoh, until Ctrl-C or
    SIGTERM (see docs/fleet.md). Prints one 'serving skills …' line when ready."""
    from skiros.remote.skills_serve import open_served_manager, serve_skills

    served = open_served_manager(
        robot,
        subsystem,
        wm_url=wm,
        task_or_scene=task_or_scene,
        sim_url=sim,
        rate=rate,
        lease_ms=lease,
        timeout=timeout,
        seed=seed,
        offer=[name.strip() for name in offer.split(",") if name.strip()] if offer is not None else None,
        trace=trace,
    )

    def say(line: str) -> None:  # flushed: a launcher reads the readiness line from a pipe
        console.print(escape(line), soft_wrap=True)
        console.file.flush()

    serve_skills(served, say=say)
