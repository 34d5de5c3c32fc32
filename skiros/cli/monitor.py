"""``skiros monitor``: the web monitor of a task, a trace, or a robot of another process
(``--connect``); and the monitor of ``skiros run --monitor``.

The page's URL is printed once, with its token: whoever has the URL may watch and control.
The server listens on loopback unless ``--host`` says otherwise. See ``docs/monitor.md``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape

from skiros.cli.common import EXIT_BAD_INPUT, console, err_console, plugins

if TYPE_CHECKING:  # the web server's modules load on first use, not with every command
    from skiros.monitor import Monitor
    from skiros.monitor.live_run import LiveRun
    from skiros.task import Task, TaskManager

LOOPBACK = "127.0.0.1"

PortOption = Annotated[int, typer.Option("--port", min=0, max=65535, help="The port to listen on (0: any free one).")]
PaceOption = Annotated[
    float | None,
    typer.Option("--pace", help="Hold a simulated clock to this many robot seconds per wall second (1: real time)."),
]


def _bad(message: str) -> typer.Exit:
    err_console.print(f"[red]error:[/red] {escape(message)}")
    return typer.Exit(EXIT_BAD_INPUT)


def _started(mon: Monitor) -> str:
    try:
        url = mon.start()
    except OSError as exc:
        mon.controller.close()
        raise _bad(f"the monitor cannot listen on {mon.server.host}:{mon.server.port}: {exc}") from None
    console.print(f"[bold]monitor[/bold] {escape(url)}", soft_wrap=True)
    from skiros.monitor.exposure import is_loopback

    if not is_loopback(mon.server.host):
        console.print(
            f"[yellow]listening on {escape(mon.server.host)}: anyone with this URL (its token) can control the robot[/yellow]"
        )
    return url


def _serve_until_interrupted(mon: Monitor) -> None:
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        mon.close()


def monitor(
    task_file: Annotated[Path | None, typer.Argument(help="A task file to load: start it from the page.")] = None,
    trace: Annotated[Path | None, typer.Option("--trace", help="A JSONL trace to replay.")] = None,
    connect: Annotated[
        str | None,
        typer.Option("--connect", help="The world served at zenoh://HOST:PORT/WORLD and the runs announced there."),
    ] = None,
    run: Annotated[
        str | None, typer.Option("--run-name", help="With --connect: show this announced run (default: the newest).")
    ] = None,
    run_now: Annotated[bool, typer.Option("--run", help="Start the task at once.")] = False,
    host: Annotated[str, typer.Option("--host", help="The address to listen on (default loopback).")] = LOOPBACK,
    port: PortOption = 8765,
    pace: PaceOption = None,
) -> None:
    """Serve the web monitor (the tree live, the world model, 3D, cameras, timeline, replay,
    control) and print its URL; Ctrl-C stops it."""
    given = [x for x in (task_file, trace, connect) if x is not None]
    if len(given) > 1:
        raise _bad("give one of TASK, --trace and --connect")
    if run is not None and connect is None:
        raise _bad("--run-name needs --connect (it names the remote run to show)")
    if run_now and task_file is None:
        raise _bad("--run needs a TASK to run")
    if pace is not None and pace <= 0:
        raise _bad(f"--pace must be > 0, got {pace:g}")
    from skiros.monitor import Monitor

    mon = Monitor(host=host, port=port, pace=pace, pm=plugins())
    try:
        task = mon.load_task(task_file) if task_file is not None else None
        if trace is not None:
            mon.open_trace(trace)
        if connect is not None:
            mon.connect(connect, run=run)
    except BaseException:
        mon.controller.close()
        raise
    _started(mon)
    if run_now and task is not None:
        mon.controller.start(task)
    _serve_until_interrupted(mon)


def run_monitor(tm: TaskManager, task: Task, port: int, pace: float | None) -> tuple[Monitor, LiveRun]:
    """The monitor of ``skiros run --monitor``: serving, showing ``tm``'s run."""
    from skiros.monitor import Monitor

    mon = Monitor(port=port, pace=pace, pm=plugins())
    live = mon.attach(tm, task)
    _started(mon)
    return mon, live


def after_run(mon: Monitor) -> None:
    """Keep the page up after the run when someone is at the terminal (until Ctrl-C)."""
    if sys.stdin.isatty():
        console.print(f"[dim]the run ended; the monitor stays at {escape(mon.url)} until Ctrl-C[/dim]", soft_wrap=True)
        _serve_until_interrupted(mon)
    else:
        mon.close()
