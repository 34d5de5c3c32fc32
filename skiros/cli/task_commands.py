"""``skiros run``, ``skiros skills``, ``skiros tree`` and ``skiros trace show``: tasks from the shell.

Bad input (a task file, scene or skill description that is wrong) raises a
``SkirosError`` before anything runs; ``skiros.cli.main`` prints it as
``error: FILE:LINE: message`` and exits with code 2. A task that runs and fails exits with 1.
"""

from __future__ import annotations

import dataclasses
import difflib
import re
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, Any

import pluggy
import py_trees
import typer
from rich.markup import escape
from rich.padding import Padding
from rich.table import Table

from skiros.cli.common import (
    console,
    load_world,
    new_output_file,
    plugin_left_out,
    plugins,
    positive,
)
from skiros.cli.trace_view import counts_text, plan_lines, render_trace, skill_line, task_header
from skiros.plugins import contributions, ontology_dirs, ontology_files
from skiros.skill import SkillDescriptionError, SkillEntry, SkillManager
from skiros.skill.conditions import Condition
from skiros.task import BuiltTask, Task, TaskFileError, TaskManager, TaskProgress, TaskReport, read_trace
from skiros.world import Ontology, OntologyCatalog, WorldModel

EXIT_TASK_FAILED = 1

trace_app = typer.Typer(no_args_is_help=True, help="Inspect run traces (JSON Lines).")

TaskFileArg = Annotated[Path, typer.Argument(help="A YAML task file (see docs/tasks.md).")]


def short_path(path: Path | str | None) -> str:
    """A path relative to the working directory when it is below it (shorter messages)."""
    if path is None:
        return ""
    p = Path(path)
    try:
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p)


def _value(wm: WorldModel, value: Any) -> str:
    return wm.ns.compact(value) if isinstance(value, str) and "://" in value else repr(value)


def task_manager(path: Path, **options: Any) -> tuple[TaskManager, Task]:
    """:meth:`~skiros.task.task_manager.TaskManager.from_task_file` with the commands' plugins: a
    broken plugin that the task does not use is a warning (``options``: ``seed``, ``trace``,
    ``wm``, ``simulator``)."""
    return TaskManager.from_task_file(path, pm=plugins(), on_plugin_error=plugin_left_out, **options)


# -- skiros run ---------------------------------------------------------------------------------
def run(
    task_file: TaskFileArg,
    seed: Annotated[
        int | None, typer.Option("--seed", min=0, help="Seed Python's and numpy's random generators.")
    ] = None,
    trace: Annotated[
        Path | None,
        typer.Option(
            "--trace",
            dir_okay=False,
            callback=new_output_file,
            help="Where to write the trace (default: out/traces/<task>-<time>.jsonl).",
        ),
    ] = None,
    save: Annotated[
        Path | None,
        typer.Option(
            "--save",
            dir_okay=False,
            callback=new_output_file,
            help="Save the world model as it is after the run (Turtle; `skiros wm show FILE` reads it).",
        ),
    ] = None,
    monitor: Annotated[
        bool, typer.Option("--monitor", help="Show the run on the web monitor (prints its URL).")
    ] = False,
    monitor_port: Annotated[
        int, typer.Option("--monitor-port", min=0, max=65535, help="The monitor's port (0: any free one).")
    ] = 8765,
    pace: Annotated[
        float | None,
        typer.Option("--pace", callback=positive, help="With --monitor: robot seconds per wall second (1: real time)."),
    ] = None,
    wm_url: Annotated[
        str | None,
        typer.Option("--wm", help="Run on the world served at zenoh://HOST:PORT/WORLD, not the task's scene."),
    ] = None,
    remote_skills: Annotated[
        bool,
        typer.Option(
            "--remote-skills",
            help="With --wm: run the skills on the skill managers of the task's robot served on that world "
            "(skiros skills serve), not in this process.",
        ),
    ] = False,
    discover_timeout: Annotated[
        float,
        typer.Option(callback=positive, help="With --remote-skills: seconds to wait for the robot's skill managers."),
    ] = 10.0,
    sim_url: Annotated[
        str | None,
        typer.Option("--sim", help="Run on the simulation served at zenoh://HOST:PORT/WORLD (skiros sim serve)."),
    ] = None,
    announce: Annotated[
        bool,
        typer.Option(
            "--announce/--no-announce",
            help="With --wm: announce the run in the served world (skiros monitor --connect shows and controls it).",
        ),
    ] = True,
) -> None:
    """Run a task file: check it, tick its tree until it ends, print a summary, write a trace.

    Exit code 0 when the task succeeds, 1 when it fails, 2 on bad input (nothing runs)."""
    if remote_skills and wm_url is None:
        raise TaskFileError("--remote-skills needs --wm zenoh://HOST:PORT/WORLD: the world the skill managers serve")
    if remote_skills and sim_url is not None:
        raise TaskFileError("--remote-skills and --sim: the skill managers drive the devices, give them --sim")
    wm = _connect(wm_url) if wm_url is not None else None
    simulator = _simulator(sim_url) if sim_url is not None else None
    tm: TaskManager | None = None
    announcer: Any = None
    discovery = None
    try:
        if remote_skills:
            from skiros.remote.skill_discovery import remote_task_manager

            tm, task, discovery = remote_task_manager(
                task_file,
                wm,  # type: ignore[arg-type]  # a RemoteWorldModel: --wm was given
                timeout=discover_timeout,
                seed=seed,
                trace=trace,
            )
        else:
            tm, task = task_manager(task_file, seed=seed, trace=trace, wm=wm, simulator=simulator)
        watchers: list[Watcher] = []
        if wm is not None and announce:
            announcer = _announce(tm, wm, task.name)
            watchers.append((announcer.on_event, _no_tick))
        if not monitor:
            report = run_task(tm, task, watchers=watchers)
        else:
            from skiros.cli.monitor import after_run, run_monitor

            tm.build(task) if task.tree is not None else None  # bad input before the page opens
            mon, live = run_monitor(tm, task, monitor_port, pace)
            try:
                report = run_task(tm, task, watchers=[*watchers, (live.on_event, live.on_tick)])
            finally:
                after_run(mon)
        if save is not None:
            tm.wm.save(save)
            console.print(f"  [dim]world:[/dim] {escape(short_path(save))}")
    finally:
        if announcer is not None:
            announcer.close()
        if tm is not None:
            tm.close()
        if discovery is not None:
            discovery.close()
        if wm is not None:
            wm.close()
    if not report.ok:
        raise typer.Exit(EXIT_TASK_FAILED)


def _connect(url: str) -> WorldModel:
    """A replica of the world served at ``url`` (skiros.remote; requests time out, see docs/remote.md)."""
    from skiros.remote import connect

    return connect(url)


def _announce(tm: TaskManager, wm: WorldModel, task: str) -> Any:
    """The run announced in the world ``wm`` replicates (skiros.monitor.run_announcer; the run's name printed)."""
    from skiros.monitor.run_announcer import RunAnnouncer

    announcer = RunAnnouncer(tm, wm.client, task)  # type: ignore[attr-defined]  # a RemoteWorldModel
    console.print(f"[dim]announced as run {escape(announcer.run)} (skiros monitor --connect URL)[/dim]")
    return announcer


def _no_tick(progress: TaskProgress) -> None:
    pass


def _simulator(url: str) -> Callable[[WorldModel, Task], Any]:
    """How a run connects to the simulation served at ``url`` (skiros.remote; requests time out, see docs/remote.md)."""
    from skiros.remote.device_proxies import RemoteSimulation

    return lambda wm, task: RemoteSimulation.for_task(url, wm, task)


Watcher = tuple[Callable[[dict[str, Any]], None], Callable[[TaskProgress], None]]


def run_task(tm: TaskManager, task: Task, watchers: Sequence[Watcher] = ()) -> TaskReport:
    """Run with a live status line and a line per finished skill; print the summary.

    A goal-state task prints its plan before running it, and each re-plan with the failure it
    answers; the task's header is printed once. ``watchers`` get every trace event and tick too
    (the monitor)."""
    wm = tm.wm
    last_update = [0.0]
    headed = [False]
    with console.status("checking the task…") as status:

        def on_event(event: dict[str, Any]) -> None:
            for watch_event, _ in watchers:
                watch_event(event)
            if event["event"] == "task_start":  # the task passed every check; it runs now
                if not headed[0]:
                    console.print(task_header(event))
                    headed[0] = True
                for line in plan_lines(event["plan"]) if event.get("plan") else ():
                    console.print(line)
                status.update("running…")
            elif event["event"] == "skill_end":
                console.print(skill_line(event))

        def on_tick(progress: TaskProgress) -> None:
            for _, watch_tick in watchers:
                watch_tick(progress)
            now = time.perf_counter()
            if now - last_update[0] < 0.05:
                return
            last_update[0] = now
            status.update(_status_text(progress))

        report = tm.run(task, on_tick=on_tick, on_event=on_event)
    print_report(report, wm)
    return report


def _status_text(progress: TaskProgress) -> str:
    running = progress.running()
    leaves = running[-2:] if running else []
    parts = []
    for skill in leaves:
        text = escape(skill.skill)
        if skill.progress is not None:
            text += f" {skill.progress:.0%}"
        if skill.message:
            text += f" ({escape(skill.message)})"
        parts.append(text)
    doing = ", ".join(parts) or "…"
    return f"tick {progress.ticks} · {progress.sim_time:.2f} s · {doing}"


def print_report(report: TaskReport, wm: WorldModel) -> None:
    """The result summary of a run."""
    counts = counts_text(report.skills)
    timing = f"{report.ticks} ticks, {report.sim_seconds:.3f} s on the task clock, {report.wall_seconds:.3f} s wall"
    if report.ok:
        console.print(f"[bold green]✓ success[/bold green]: {counts}; {timing}")
    else:
        failure = report.failure
        console.print(f"[bold red]✗ failure[/bold red]: {counts}; {timing}")
        if failure is not None:
            kind = f" [{failure.kind.value}]" if failure.kind else ""
            console.print(f"  [red]{escape(failure.skill)}{escape(kind)}[/red] {escape(failure.message)}")
            if failure.condition is not None:
                iri = f" ({wm.ns.compact(failure.condition.iri)})" if failure.condition.iri else ""
                console.print(f"  condition: {escape(failure.condition.describe())}{escape(iri)}")
            if failure.elements:
                console.print(f"  elements: {escape(', '.join(wm.ns.compact(e) for e in failure.elements))}")
    goal = report.goal.result if report.goal is not None else None
    if goal is not None and report.ok:
        console.print(f"  [dim]goal:[/dim] {escape(goal.message)}")
    if report.params:
        values = "  ".join(f"{k}={_value(wm, v)}" for k, v in report.params.items())
        console.print(f"  [dim]variables:[/dim] {escape(values)}")
    if report.trace is not None:
        console.print(f"  [dim]trace:[/dim] {escape(short_path(report.trace))}")


# -- skiros skills ------------------------------------------------------------------------------
def skills(
    ctx: typer.Context,
    names: Annotated[
        list[str] | None,
        typer.Option(
            "--skill", help="Only this skill (a prefixed name or IRI, e.g. common:Wait; repeatable)."
        ),  # an option: an argument of the group would take `serve` for a skill name
    ] = None,
    scene: Annotated[
        str | None, typer.Option(help="Load this scene (a path or a shipped scene name) to check the skills against.")
    ] = None,
) -> None:
    """List the skills the plugins offer (all, or those named): parameters (name, type, usage,
    default) and the pre-, hold- and post-conditions the framework checks around it.
    (`skiros skills serve` serves a skill manager to other processes.)"""
    if ctx.invoked_subcommand is not None:
        return
    pm = plugins()
    if scene is not None:
        wm = load_world(scene, pm)
    else:
        wm = WorldModel(Ontology.load(ontology_files(pm), catalog=OntologyCatalog(ontology_dirs(pm))))
    entries = load_all_skills(wm, pm)
    if names:
        known = {wm.ns.compact(e.description.iri) for e in entries}
        wanted = set()
        for name in names:
            iri = _skill_iri(wm, name)
            if iri is None or wm.ns.compact(iri) not in known:
                close = difflib.get_close_matches(name, sorted(known), n=1)
                hint = f" (did you mean {close[0]}?)" if close else ""
                raise typer.BadParameter(f"no skill {name} is loaded{hint}", param_hint="--skill")
            wanted.add(iri)
        entries = [e for e in entries if e.description.iri in wanted]
    if not entries:
        console.print("no skills: no plugin offers any (skiros_skills hook)")
        return
    for entry in entries:
        print_skill(wm, entry)
    console.print(f"[dim]{len(entries)} skill{'s' if len(entries) != 1 else ''}[/dim]")


def _skill_iri(wm: WorldModel, name: str) -> str | None:
    try:
        return wm.iri(name)
    except KeyError:  # an unknown prefix
        return None


def load_all_skills(wm: WorldModel, pm: pluggy.PluginManager) -> list[SkillEntry]:
    """Every plugin skill, loaded (and so checked against its description) by a manager of its
    own subsystem; skills for any subsystem are listed once, under ``any``."""
    entries: list[SkillEntry] = []
    for plugin, found in contributions(pm, "skiros_skills", plugin_left_out):
        by_subsystem: dict[str, list[Any]] = {}
        for impl in found or ():
            by_subsystem.setdefault(getattr(impl, "subsystem", None) or "any", []).append(impl)
        try:
            loaded = [e for subsystem, group in by_subsystem.items() for e in SkillManager(wm, subsystem).load(group)]
        except SkillDescriptionError as exc:  # a broken plugin costs its own skills
            plugin_left_out(plugin, exc)
            continue
        entries.extend(loaded)
    return sorted(entries, key=lambda e: wm.ns.compact(e.description.iri))


def _formal(condition: Condition, wm: WorldModel) -> str:
    """The condition without its label, IRIs compacted (``not gripper skiros:contain some skiros:Part``)."""
    try:
        bare = dataclasses.replace(condition, label="")  # type: ignore[type-var]  # a dataclass, else TypeError below
    except TypeError:
        return ""
    text = bare.describe()
    return re.sub(r"[a-z][a-z0-9+.-]*://[^\s,)]+", lambda m: wm.ns.compact(m.group()), text)


def print_skill(wm: WorldModel, entry: SkillEntry) -> None:
    d = entry.description
    short = wm.ns.compact
    head = f"[bold cyan]{escape(short(d.iri))}[/bold cyan]  {escape(d.label)}"
    where = f"{entry.impl.__module__}.{entry.impl.__qualname__}" if entry.impl is not None else "in another process"
    head += f"  [dim]{escape(where)} · subsystem {escape(entry.manager)}"
    head += "" if d.available_for_planning else " · not for planning"
    console.print(head + "[/dim]")
    if d.comment:
        console.print(f"  {escape(d.comment)}")
    if d.parameters:
        table = Table("parameter", "type", "usage", "default", box=None, padding=(0, 2), pad_edge=False)
        for p in d.parameters.values():
            table.add_row(p.name, short(p.type), p.usage.value, "" if p.default is None else repr(p.default))
        console.print(Padding(table, (0, 0, 0, 2), expand=False))
    for what, conditions in (("pre", d.preconditions), ("hold", d.holdconditions), ("post", d.postconditions)):
        for i, condition in enumerate(conditions):
            formal = _formal(condition, wm)
            extra = f"  [dim]{escape(formal)}[/dim]" if formal and formal != condition.describe() else ""
            label = f"{what}:" if i == 0 else ""
            console.print(f"  {label:<6}{escape(condition.describe())}{extra}")
    console.print()


# -- skiros tree --------------------------------------------------------------------------------
def tree(
    task_file: TaskFileArg,
    dot: Annotated[bool, typer.Option("--dot", help="Print the tree as Graphviz DOT source.")] = False,
) -> None:
    """Print the expanded behaviour tree of a task (compound skills expanded), checked as for a run."""
    tm, task = task_manager(task_file, trace=False)
    built = tm.build(task)
    if dot:
        console.print(dot_source(built), markup=False, highlight=False, soft_wrap=True)
    else:
        console.print(py_trees.display.unicode_tree(built.root), markup=False, highlight=False, soft_wrap=True)


def dot_source(built: BuiltTask) -> str:
    """DOT text of the tree.

    Written here rather than taken from ``py_trees.display.dot_tree``: that one names DOT
    nodes after the behaviours, and pydot reads ``common:WmPick`` as node ``common``, port
    ``WmPick`` (every skill of a prefix collapses into one node); it also needs pydot."""
    return simple_dot(built.root)


_SHAPES = {
    py_trees.composites.Sequence: ("box", "orange"),
    py_trees.composites.Selector: ("octagon", "cyan"),
    py_trees.composites.Parallel: ("parallelogram", "gold"),
    py_trees.decorators.Decorator: ("ellipse", "ghostwhite"),
}


def simple_dot(root: py_trees.behaviour.Behaviour) -> str:
    """A DOT digraph of a py_trees tree without pydot: one node per behaviour, edges to children."""

    def quote(text: str) -> str:
        return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'

    lines = [f"digraph {quote(root.name)} {{", "  graph [fontname=times, ordering=out];", "  node [fontname=times];"]

    def preorder(node: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
        return [node, *(n for child in node.children for n in preorder(child))]

    nodes = preorder(root)  # the root is n0, children follow their parent
    ids = {id(node): f"n{i}" for i, node in enumerate(nodes)}
    for node in nodes:
        shape, color = next(
            (v for cls, v in _SHAPES.items() if isinstance(node, cls) and not _is_skill(node)), ("ellipse", "gray")
        )
        lines.append(f"  {ids[id(node)]} [label={quote(node.name)}, shape={shape}, style=filled, fillcolor={color}];")
    for node in nodes:
        for child in node.children:
            lines.append(f"  {ids[id(node)]} -> {ids[id(child)]};")
    lines.append("}")
    return "\n".join(lines)


def _is_skill(node: py_trees.behaviour.Behaviour) -> bool:
    from skiros.skill.behaviour import SkillRunner

    return isinstance(node, SkillRunner)


# -- skiros trace show --------------------------------------------------------------------------
@trace_app.command("show")
def trace_show(
    file: Annotated[Path, typer.Argument(help="A trace file written by `skiros run` (JSON Lines).")],
    params: Annotated[bool, typer.Option("--params/--no-params", help="Show each skill's parameters.")] = True,
    changes: Annotated[int, typer.Option(min=0, help="World-model changes shown per skill (at most).")] = 6,
) -> None:
    """Render a trace as a timeline: skills (nested), durations, failures, world-model changes."""
    console.print(render_trace(read_trace(file), max_changes=changes, params=params), soft_wrap=True)
