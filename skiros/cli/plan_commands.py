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

from skiros.cli.common import EXIT_BAD_INPUT, console, err_console, output_folder, positive
from skiros.cli.task_commands import task_manager
from skiros.task import Task

if TYPE_CHECKING:
    from skiros.task.planning.executor import PlanningOptions
    from skiros.task.planning.pddl import PlanningProblem
    from skiros.world import WorldModel

EXIT_NO_PLAN = 1
#: skills named per line of the concise list of skills left out of planning
SHOWN_NAMES = 4

TaskFileArg = Annotated[Path, typer.Argument(help="A YAML task file with a goal: (see docs/planning.md).")]
PlannerOpt = Annotated[
    str | None, typer.Option("--planner", help="auto, fast-downward or pyperplan (default: the task's, else auto).")
]
TimeoutOpt = Annotated[
    float | None, typer.Option("--timeout", callback=positive, help="Seconds the planner may take (default 10).")
]


def _options(task: Task, planner: str | None, timeout: float | None) -> PlanningOptions:
    from skiros.task.planning.executor import PlanningOptions

    return PlanningOptions.of(task, planner=planner, timeout=timeout)


def plan(
    task_file: TaskFileArg,
    planner: PlannerOpt = None,
    timeout: TimeoutOpt = None,
    why: Annotated[
        bool, typer.Option("--why", help="List each skill left out of planning with its reason (default: grouped).")
    ] = False,
) -> None:
    """Plan a goal-state task from its scene and print the plan (nothing runs)."""
    from skiros.task.planning.diagnosis import explain_unreachable
    from skiros.task.planning.goal import resolve_goal
    from skiros.task.planning.planner import PlannerError, PlanStatus

    tm, task = task_manager(task_file, trace=False)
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
    if not result.ok:
        console.print(f"[red]no plan[/red] ({result.status.value}): {escape(result.message)}")
        if task.goal is not None and result.status is PlanStatus.UNSOLVABLE:
            reason = explain_unreachable(resolve_goal(task.goal, wm), problem.skills, wm)
            console.print(f"  [red]why:[/red] {escape(reason)}")
    elif not result.steps:
        console.print("[green]the goal already holds[/green]: nothing to do")
    else:
        table = Table(show_edge=False, pad_edge=False, box=None)
        for column in ("#", "skill", "parameters", "manager"):
            table.add_column(column, style="dim" if column == "#" else None)
        for i, step in enumerate(result.steps, start=1):
            params = ", ".join(f"{k}={wm.ns.compact(v)}" for k, v in step.params.items())
            table.add_row(str(i), escape(wm.ns.compact(step.skill.iri)), escape(params), escape(step.manager))
        console.print(table)
        console.print(f"[green]{len(result.steps)} step(s)[/green], validated (simulated over the whole problem)")
    print_left_out(problem, wm, why)
    if why or not result.ok:
        for note in result.notes:
            console.print(f"  [dim]no plan in a smaller problem: {escape(note)}[/dim]")
        if result.restriction:
            console.print(f"  [dim]planned in the sub-problem {escape(result.restriction)}[/dim]")
    if not result.ok:
        raise typer.Exit(EXIT_NO_PLAN)


def print_left_out(problem: PlanningProblem, wm: WorldModel, why: bool) -> None:
    """The skills left out of planning: one line per kind of reason (the skills named, a few at
    most), or with ``why`` one line per skill with its reason, and the pre-conditions the planner
    cannot express."""
    skills = problem.skills
    groups = skills.left_out_by_group()
    if groups and not why:
        console.print("[dim]left out of planning (--why: each skill and why):[/dim]")
    for group, iris in groups.items():
        iris = sorted(iris, key=wm.ns.compact)
        if why:
            console.print(f"[dim]left out, {escape(group)}:[/dim]")
            for iri in iris:
                reason = skills.excluded[iri]
                detail = f": {reason}" if reason != group else ""
                console.print(f"  [dim]{escape(wm.ns.compact(iri))}{escape(detail)}[/dim]")
            continue
        names = [wm.ns.compact(iri) for iri in iris]
        shown = ", ".join(names[:SHOWN_NAMES]) + (
            f", … ({len(names) - SHOWN_NAMES} more)" if len(names) > SHOWN_NAMES else ""
        )
        console.print(
            f"  [dim]{len(names)} {'skill' if len(names) == 1 else 'skills'} {escape(group)}: {escape(shown)}[/dim]"
        )
    runtime = sorted(problem.runtime_only.items())
    if why:
        for action, conditions in runtime:
            for text in conditions:
                console.print(f"  [dim]{escape(action)}: checked only when it starts: {escape(text)}[/dim]")
    elif runtime:
        count = sum(len(c) for _, c in runtime)
        console.print(
            f"  [dim]{count} pre-condition(s) the planner cannot express are checked when their skill starts[/dim]"
        )


def pddl(
    task_file: TaskFileArg,
    out: Annotated[
        Path, typer.Option("--out", callback=output_folder, help="Folder for domain.pddl and problem.pddl.")
    ] = Path("out/pddl"),
) -> None:
    """Write a goal-state task's planning domain and problem as PDDL, for use with any planner."""
    from skiros.task.planning.executor import PlanningOptions, goal_skills, plan_robot
    from skiros.task.planning.goal import resolve_goal
    from skiros.task.planning.pddl import build_problem

    tm, task = task_manager(task_file, trace=False)
    try:
        if task.goal is None:
            err_console.print(f"[red]error:[/red] {escape(str(task_file))}: the task has no goal: to export")
            raise typer.Exit(EXIT_BAD_INPUT)
        options = PlanningOptions.of(task)
        problem = build_problem(
            tm.wm,
            goal_skills(tm, options, task),
            resolve_goal(task.goal, tm.wm),
            name=task.name,
            robot=plan_robot(tm.wm, task),
        )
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
