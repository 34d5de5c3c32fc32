"""``skiros plan`` and ``skiros pddl``: a goal-state task's plan, or its PDDL, without running it.

Bad input (a task file or goal that names unknown things) exits with code 2 through
``skiros.cli.main``; no plan (unsolvable, timeout) exits with 1; a planner that is missing or
crashes exits with 2, naming it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape
from rich.table import Table

from skiros.cli.common import EXIT_BAD_INPUT, console, err_console
from skiros.task import Task, TaskManager

if TYPE_CHECKING:
    from skiros.task.planning.executor import PlanningOptions

EXIT_NO_PLAN = 1

TaskFileArg = Annotated[Path, typer.Argument(help="A YAML task file with a goal: (see docs/planning.md).")]
PlannerOpt = Annotated[
    str | None, typer.Option("--planner", help="auto, fast-downward or pyperplan (default: the task's, else auto).")
]
TimeoutOpt = Annotated[float | None, typer.Option("--timeout", help="Seconds the planner may take (default 10).")]


def _options(task: Task, planner: str | None, timeout: float | None) -> PlanningOptions:
    from skiros.task.planning.executor import PlanningOptions

    return PlanningOptions.of(task, planner=planner, timeout=timeout)


def plan(
    task_file: TaskFileArg,
    planner: PlannerOpt = None,
    timeout: TimeoutOpt = None,
    why: Annotated[bool, typer.Option("--why", help="Also list the skills left out of planning and why.")] = False,
) -> None:
    """Plan a goal-state task from its scene and print the plan (nothing runs)."""
    from skiros.task.planning.planner import PlannerError

    tm, task = TaskManager.from_task_file(task_file, trace=False)
    try:
        problem, result = tm.plan(task, _options(task, planner, timeout))
    except PlannerError as exc:
        err_console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(EXIT_BAD_INPUT) from exc
    finally:
        tm.close()
    wm = tm.wm
    model = problem.model
    console.print(
        f"[bold]plan for {escape(repr(task.name))}[/bold] [dim]· {len(model.objects)} objects · "
        f"{len(model.schemas)} actions · {problem.facts} initial facts · {result.planner} "
        f"{result.seconds * 1000:.0f} ms[/dim]"
    )
    if why or not result.ok:
        for iri, reason in sorted(problem.skills.excluded.items()):
            console.print(f"  [dim]left out {escape(wm.ns.compact(iri))}: {escape(reason)}[/dim]")
        for action, conditions in sorted(problem.runtime_only.items()):
            for text in conditions:
                console.print(f"  [dim]{escape(action)}: checked only when it starts: {escape(text)}[/dim]")
        for note in result.notes:
            console.print(f"  [dim]no plan in a smaller problem: {escape(note)}[/dim]")
        if result.restriction:
            console.print(f"  [dim]planned in the sub-problem {escape(result.restriction)}[/dim]")
    if not result.ok:
        console.print(f"[red]no plan[/red] ({result.status.value}): {escape(result.message)}")
        raise typer.Exit(EXIT_NO_PLAN)
    if not result.steps:
        console.print("[green]the goal already holds[/green]: nothing to do")
        return
    table = Table(show_edge=False, pad_edge=False, box=None)
    for column in ("#", "skill", "parameters", "manager"):
        table.add_column(column, style="dim" if column == "#" else None)
    for i, step in enumerate(result.steps, start=1):
        params = ", ".join(f"{k}={wm.ns.compact(v)}" for k, v in step.params.items())
        table.add_row(str(i), escape(wm.ns.compact(step.skill.iri)), escape(params), escape(step.manager))
    console.print(table)
    console.print(f"[green]{len(result.steps)} step(s)[/green], validated (simulated over the whole problem)")


def pddl(
    task_file: TaskFileArg,
    out: Annotated[Path, typer.Option("--out", help="Folder for domain.pddl and problem.pddl.")] = Path("out/pddl"),
) -> None:
    """Write a goal-state task's planning domain and problem as PDDL, for use with any planner."""
    from skiros.task.planning.executor import PlanningOptions, goal_skills
    from skiros.task.planning.goal import resolve_goal
    from skiros.task.planning.pddl import build_problem

    tm, task = TaskManager.from_task_file(task_file, trace=False)
    try:
        if task.goal is None:
            err_console.print(f"[red]error:[/red] {escape(str(task_file))}: the task has no goal: to export")
            raise typer.Exit(EXIT_BAD_INPUT)
        options = PlanningOptions.of(task)
        problem = build_problem(tm.wm, goal_skills(tm, options, task), resolve_goal(task.goal, tm.wm), name=task.name)
        try:
            domain_path, problem_path = problem.write_pddl(out)
        except OSError as exc:
            where = exc.filename or out
            err_console.print(
                f"[red]error:[/red] {escape(str(where))}: cannot write the PDDL: {escape(exc.strerror or str(exc))}"
            )
            raise typer.Exit(EXIT_BAD_INPUT) from None
    finally:
        tm.close()
    console.print(f"wrote {escape(str(domain_path))} and {escape(str(problem_path))}")
