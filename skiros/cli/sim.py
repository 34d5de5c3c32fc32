"""``skiros sim …``: a simulation in its own process, its devices served over Zenoh."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from skiros.cli.common import console

app = typer.Typer(no_args_is_help=True, help="Simulations in their own process (see docs/remote.md).")


@app.command("serve")
def serve(
    task_or_scene: Annotated[
        str, typer.Argument(help="A task file (its simulation: section), a scene file, or a shipped scene's name.")
    ],
    world: Annotated[
        str | None,
        typer.Option(
            help="The world's name in the key space skiros/<world>/sim/… (default: --wm's, else the scene's)."
        ),
    ] = None,
    wm_url: Annotated[
        str | None,
        typer.Option("--wm", help="Build the twin from the world served at zenoh://HOST:PORT/WORLD and follow it."),
    ] = None,
    seed: Annotated[
        int | None, typer.Option(min=0, help="Seed of the simulation when the task's simulation: section gives none.")
    ] = None,
    listen: Annotated[
        list[str] | None,
        typer.Option("--listen", help="Zenoh endpoint to listen on (repeatable; default tcp/127.0.0.1:7448)."),
    ] = None,
    connect: Annotated[
        list[str] | None, typer.Option("--connect", help="Zenoh endpoint to connect to, e.g. a router (repeatable).")
    ] = None,
    auth: Annotated[
        Path | None, typer.Option(help="Require Zenoh user/password authentication: a file of user:password lines.")
    ] = None,
    read_only: Annotated[
        list[str] | None,
        typer.Option("--read-only", help="A user of --auth who may read the clock and states, not drive (repeatable)."),
    ] = None,
    max_request_bytes: Annotated[int, typer.Option(min=1, help="Larger requests get an error reply.")] = 16 * 2**20,
    zenoh_config: Annotated[
        Path | None, typer.Option(help="A Zenoh JSON5 configuration merged under these settings (TLS, …).")
    ] = None,
) -> None:
    """Run a task's simulation in this process and serve its devices and clock until Ctrl-C or SIGTERM.

    Loopback only unless --listen says otherwise; prints one 'serving the simulation …' line when ready.
    Tasks drive it with `skiros run TASK --sim zenoh://HOST:PORT/WORLD`."""
    from skiros.remote.device_server import DeviceServerLimits
    from skiros.remote.sim_serve import DEFAULT_SIM_LISTEN, open_simulation, serve_simulation

    served = open_simulation(task_or_scene, seed=seed, wm_url=wm_url, world=world)

    def say(line: str) -> None:  # flushed: a launcher reads the readiness line from a pipe
        console.print(escape(line), soft_wrap=True)
        console.file.flush()

    serve_simulation(
        served,
        listen=listen or [DEFAULT_SIM_LISTEN],
        connect=connect or [],
        auth=auth,
        read_only=read_only or [],
        limits=DeviceServerLimits(max_request_bytes=max_request_bytes),
        zenoh_config=zenoh_config,
        say=say,
    )
