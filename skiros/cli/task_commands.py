"""``skiros run``, ``skiros skills``, ``skiros tree`` and ``skiros trace show``: tasks from the shell.

Bad input (a task file, scene or skill description that is wrong) raises a
``WorldModelError`` before anything runs; ``skiros.cli.main`` prints it as
``error: FILE:LINE: message`` and exits with code 2. A task that runs and fails exits with 1.
"""

from __future__ import annotations

import dataclasses
import re
import time
from pathlib import Path
from typing import Annotated, Any

import py_trees
import typer
from rich.markup import escape
from rich.padding import Padding
from rich.table import Table
from rich.text import Text

from skiros.cli.common import console, load_world
from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
from skiros.skill import SkillEntry, SkillManager
from skiros.skill.conditions import Condition
from skiros.task import BuiltTask, Task, TaskManager, TaskProgress, TaskReport, read_trace, render_trace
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


# -- skiros run ---------------------------------------------------------------------------------
def run(
    task_file: TaskFileArg,
    seed: Annotated[int | None, typer.Option("--seed", help="Seed Python's and numpy's random generators.")] = None,
    trace: Annotated[
        Path | None, typer.Option("--trace", help="Where to write the trace (default: out/traces/<task>-<time>.jsonl).")
    ] = None,
    wm_url: Annotated[
        str | None,
        typer.Option("--wm", help="Run on the world served at zenoh://HOST:PORT/WORLD, not the task's scene."),
    ] = None,
) -> None:
    """Run a task file: check it, tick its tree until it ends, print a summary, write a trace.

    Exit code 0 when the task succeeds, 1 when it fails, 2 on bad input (nothing runs)."""
    wm = _connect(wm_url) if wm_url is not None else None
    try:
        tm, task = TaskManager.from_task_file(task_file, seed=seed, trace=trace, wm=wm)
        report = run_task(tm, task)
    finally:
        if wm is not None:
            wm.close()
    if not report.ok:
        raise typer.Exit(EXIT_TASK_FAILED)


def _connect(url: str) -> WorldModel:
    """A replica of the world served at ``url`` (skiros.remote; requests time out, see docs/remote.md)."""
    from skiros.remote import connect

    return connect(url)


def run_task(tm: TaskManager, task: Task) -> TaskReport:
    """Run with a live status line and a line per finished skill; print the summary."""
    wm = tm.wm
    last_update = [0.0]
    with console.status("checking the task…") as status:

        def on_event(event: dict[str, Any]) -> None:
            if event["event"] == "task_start":  # the task passed every check; it runs now
                console.print(
                    f"[bold]task {escape(repr(task.name))}[/bold] [dim]{escape(short_path(task.path))} · scene "
                    f"{escape(short_path(task.scene))}"
                    + (f" · robot {escape(task.robot)}" if task.robot else "")
                    + (f" · seed {event['seed']}" if event.get("seed") is not None else "")
                    + f" · {task.clock} clock at {task.rate:g} Hz[/dim]"
                )
                status.update("running…")
            elif event["event"] == "skill_end":
                console.print(_skill_line(event))

        def on_tick(progress: TaskProgress) -> None:
            now = time.perf_counter()
            if now - last_update[0] < 0.05:
                return
            last_update[0] = now
            status.update(_status_text(progress))

        report = tm.run(task, on_tick=on_tick, on_event=on_event)
    print_report(report, wm)
    return report


def _skill_line(event: dict[str, Any]) -> Text:
    mark, style = ("✓", "green") if event["status"] == "success" else ("✗", "red")
    line = Text("  " + "  " * int(event.get("depth", 0)))
    line.append(f"{mark} ", style=style)
    line.append(event["skill"], style="bold")
    if event.get("node") and event["node"] != event["skill"]:
        line.append(f" ({event['node']})", style="dim")
    if event.get("failure"):
        line.append(f" [{event['failure']}]", style=style)
    if event.get("message"):
        line.append(f"  {event['message']}")
    line.append(f"  {event.get('sim_duration', 0.0):.3f} s", style="dim")
    return line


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
    skills = report.skills
    counts = f"{skills.get('succeeded', 0)} skill runs succeeded"
    if skills.get("failed"):
        counts += f", {skills['failed']} failed"
    if skills.get("preempted"):
        counts += f", {skills['preempted']} preempted"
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
    if report.params:
        values = "  ".join(f"{k}={_value(wm, v)}" for k, v in report.params.items())
        console.print(f"  [dim]variables:[/dim] {escape(values)}")
    if report.trace is not None:
        console.print(f"  [dim]trace:[/dim] {escape(short_path(report.trace))}")


# -- skiros skills ------------------------------------------------------------------------------
def skills(
    scene: Annotated[
        str | None, typer.Option(help="Load this scene (a path or a shipped scene name) to check the skills against.")
    ] = None,
) -> None:
    """List every skill the plugins offer: parameters (name, type, usage, default) and the
    pre-, hold- and post-conditions the framework checks around it."""
    pm = plugin_manager()
    if scene is not None:
        wm = load_world(scene, pm)
    else:
        wm = WorldModel(Ontology.load(ontology_files(pm), catalog=OntologyCatalog(ontology_dirs(pm))))
    entries = load_all_skills(wm, pm)
    if not entries:
        console.print("no skills: no plugin offers any (skiros_skills hook)")
        return
    for entry in entries:
        print_skill(wm, entry)
    console.print(f"[dim]{len(entries)} skills[/dim]")


def load_all_skills(wm: WorldModel, pm: Any) -> list[SkillEntry]:
    """Every plugin skill, loaded (and so checked against its description) by a manager of its
    own subsystem; skills for any subsystem are listed once, under ``any``."""
    impls = [impl for found in pm.hook.skiros_skills() for impl in (found or ())]
    by_subsystem: dict[str, list[Any]] = {}
    for impl in impls:
        by_subsystem.setdefault(getattr(impl, "subsystem", None) or "any", []).append(impl)
    entries: list[SkillEntry] = []
    for subsystem, group in by_subsystem.items():
        entries.extend(SkillManager(wm, subsystem).load(group))
    return sorted(entries, key=lambda e: wm.ns.compact(e.description.iri))


def _formal(condition: Condition, wm: WorldModel) -> str:
    """The condition without its label, IRIs compacted (``not gripper skiros:contain some skiros:Part``)."""
    try:
        bare = dataclasses.replace(condition, label="")  # type: ignore[type-var]
    except TypeError:
        return ""
    text = bare.describe()
    return re.sub(r"[a-z][a-z0-9+.-]*://[^\s,)]+", lambda m: wm.ns.compact(m.group()), text)


def print_skill(wm: WorldModel, entry: SkillEntry) -> None:
    d = entry.description
    short = wm.ns.compact
    head = f"[bold cyan]{escape(short(d.iri))}[/bold cyan]  {escape(d.label)}"
    head += (
        f"  [dim]{escape(entry.impl.__module__)}.{escape(entry.impl.__qualname__)} · subsystem {escape(entry.manager)}"
    )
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
    tm, task = TaskManager.from_task_file(task_file, trace=False)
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
    changes: Annotated[int, typer.Option(help="World-model changes shown per skill (at most).")] = 6,
) -> None:
    """Render a trace as a timeline: skills (nested), durations, failures, world-model changes."""
    console.print(render_trace(read_trace(file), max_changes=changes, params=params), soft_wrap=True)
