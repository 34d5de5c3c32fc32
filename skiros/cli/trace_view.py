"""How task runs look in the terminal: one renderer of a skill event, shared by the live output
of ``skiros run`` and by ``skiros trace show``; a goal's plans; the counts of a run.

A skill event (a trace ``skill_end``) prints as one line: ``✓`` for a success, ``✗`` (red) for
a failure, and ``○`` (dimmed) for a check answered no — a skill that a selector, a
``repeat_until`` or a ``no_fail`` used to choose a branch (the trace's ``answered``; see
``docs/tasks.md``). A real failure that a selector moved past stays red and says who handled it.
"""

from __future__ import annotations

from typing import Any

from rich.console import Group, RenderableType
from rich.markup import escape
from rich.text import Text

from skiros.task.trace import show_value

MARKS = {"success": ("✓", "green"), "failure": ("✗", "red"), "running": ("…", "yellow")}
ANSWERED_MARK = "○"
#: the words of a failure kind in "re-plan 2 after ks:FetchPart failed its post-condition"
_FAILED = {
    "precondition": "failed its pre-condition",
    "hold": "failed a hold-condition",
    "postcondition": "failed its post-condition",
    "timeout": "timed out",
    "preempted": "was preempted",
}


def params_text(params: dict[str, Any]) -> str:
    return "  ".join(f"{k}={show_value(v)}" for k, v in params.items())


def skill_line(event: dict[str, Any], *, started_at: float | None = None) -> Text:
    """One line for a ``skill_end`` event, indented by its depth.

    Live (``started_at`` None): the simulated duration at the end. On a timeline
    (``started_at``: when the run started): the start time and the duration first."""
    indent = "  " * int(event.get("depth", 0))
    duration = float(event.get("sim_duration", 0.0))
    times = "" if started_at is None else f"{started_at:>8.3f}s  {duration:>7.3f}s  "
    line = Text(f"  {times}{indent}")
    if event.get("answered"):
        line.append(f"{ANSWERED_MARK} ", style="dim")
        line.append(event["skill"], style="dim bold")
        if event.get("node") and event["node"] != event["skill"]:
            line.append(f" ({event['node']})", style="dim")
        line.append(f" — no: {event.get('message') or event.get('failure') or 'failed'}", style="dim")
    else:
        mark, style = MARKS.get(event["status"], ("?", "white"))
        line.append(f"{mark} ", style=style)
        line.append(event["skill"], style="bold")
        if event.get("node") and event["node"] != event["skill"]:
            line.append(f" ({event['node']})", style="dim")
        if event.get("failure"):
            line.append(f" [{event['failure']}]", style=style)
        if not event.get("started", True):
            line.append("  did not start", style=style)
        if event.get("message"):
            line.append(f"  {event['message']}", style=None if event["status"] == "success" else style)
        handler = event.get("handled_by")
        if handler and event["status"] == "failure":
            line.append(f"  (handled by the {handler['kind']} '{handler['node']}')", style="dim")
    if started_at is None:
        line.append(f"  {duration:.3f} s", style="dim")
    return line


def counts_text(counts: dict[str, int]) -> str:
    """``39 skill runs succeeded, 15 checks answered no, 1 failed`` (zeros left out)."""
    text = f"{counts.get('succeeded', 0)} skill runs succeeded"
    answered = counts.get("answered", 0)
    if answered:
        text += f", {answered} {'check' if answered == 1 else 'checks'} answered no"
    if counts.get("failed"):
        text += f", {counts['failed']} failed"
    if counts.get("preempted"):
        text += f", {counts['preempted']} preempted"
    return text


def failed_text(failure: dict[str, Any]) -> str:
    """``ks:FetchPart failed its post-condition: expected ...`` for a trace failure record."""
    message = str(failure.get("message") or "")
    skill = str(failure.get("skill") or "")
    if skill.startswith(("task ", "goal ")):  # not a skill's failure: the plan ran but the goal does not hold
        return message
    for prefix in ("post-condition failed: ", "hold-condition failed: "):
        message = message.removeprefix(prefix)
    verb = _FAILED.get(str(failure.get("kind")), "failed")
    return f"{skill} {verb}: {message}" if message else f"{skill} {verb}"


def plan_lines(plan: dict[str, Any]) -> list[Text]:
    """A goal's plan before it runs: ``plan 1 …`` or ``re-plan 2 after …``, then its numbered steps."""
    attempt = int(plan.get("attempt", 1))
    steps = list(plan.get("steps") or [])
    status = plan.get("status", "solved")
    planner = f" ({plan['planner']}, {plan.get('seconds', 0.0) * 1000:.0f} ms)" if plan.get("planner") else ""
    if status == "holds":
        outcome, colon = "the goal already holds: nothing to do", ""
    elif status != "solved":
        outcome, colon = f"no plan ({status}{': ' + plan['message'] if plan.get('message') else ''})", ""
    else:
        outcome, colon = f"{len(steps)} step{'s' if len(steps) != 1 else ''}{planner}", ":"
    after = plan.get("replanned_after")
    style = "cyan" if status in ("solved", "holds") else "red"
    if attempt <= 1 or not after:
        head = Text(f"  plan {attempt}", style=f"bold {style}")
        head.append(f" to reach {plan.get('goal', 'the goal')} — {outcome}{colon}", style=style)
    else:
        head = Text(f"  re-plan {attempt}", style=f"bold {style}")
        head.append(f" after {failed_text(after)} — {outcome}{colon}", style=style)
    return [head, *(Text(f"    {i}. {step}", style="cyan") for i, step in enumerate(steps, start=1))]


def task_header(head: dict[str, Any]) -> Text:
    """The first line of a run: the task's name, then its file, scene, robot, seed and clock, dimmed."""
    title = Text.from_markup(f"[bold]task {escape(repr(head.get('task', '?')))}[/bold]")
    facts = [
        f"file {head['file']}" if head.get("file") else None,
        f"scene {head['scene']}" if head.get("scene") else None,
        f"robot {head['robot']}" if head.get("robot") else None,
        f"seed {head['seed']}" if head.get("seed") is not None else None,
        f"{head.get('clock', 'simulated')} clock at {head.get('rate', 0):g} Hz",
    ]
    title.append(" " + " · ".join(f for f in facts if f), style="dim")
    return title


def render_trace(events: list[dict[str, Any]], *, max_changes: int = 6, params: bool = True) -> RenderableType:
    """A timeline of a trace: one line per skill run (indented by nesting) with its start,
    duration, outcome and the world-model changes it made; failures with their condition."""
    head = events[0]
    lines: list[RenderableType] = []
    title = task_header(head)
    title.append(
        (" · no seed" if head.get("seed") is None else "")
        + (f" · started {head['started_at']}" if head.get("started_at") else ""),
        style="dim",
    )
    lines.append(title)
    if head.get("plan"):
        lines.extend(plan_lines(head["plan"]))
    if head.get("params"):
        lines.append(Text("  variables: " + params_text(head["params"]), style="dim"))
    lines.append(Text(f"  {'sim t':>9}  {'took':>8}", style="dim"))
    # a goal's run holds one segment per attempt, each from its task_start, its skill ids its own
    segment = 0
    segments = []
    for event in events:
        segment += event["event"] == "task_start"
        segments.append(segment)
    starts = {(n, e["id"]): e for n, e in zip(segments, events, strict=True) if e["event"] == "skill_start"}
    ended = {(n, e["id"]) for n, e in zip(segments, events, strict=True) if e["event"] == "skill_end"}
    pad = " " * 23

    def detail(indent: str, text: str, style: str = "dim") -> None:
        lines.append(Text(f"{pad}{indent}  {text}", style=style))

    for n, event in zip(segments[1:], events[1:], strict=True):
        kind = event["event"]
        indent = "  " * int(event.get("depth", 0))
        if kind == "task_start" and event.get("plan"):  # a goal's next attempt
            lines.extend(plan_lines(event["plan"]))
        elif kind == "skill_start" and (n, event["id"]) not in ended:
            line = Text(f"  {event['sim_time']:>8.3f}s  {'':>8}  {indent}")
            line.append("… ", style="yellow")
            line.append(event["skill"], style="bold")
            line.append("  never ended (the run stopped)", style="yellow")
            lines.append(line)
        elif kind == "skill_end":
            start = starts.get((n, event["id"]))
            lines.append(skill_line(event, started_at=start["sim_time"] if start else event["sim_time"]))
            shown = start["params"] if start else event.get("params", {})
            if params and shown:
                detail(indent, params_text(shown))
            why = "dim" if event.get("answered") else "red"
            if event.get("condition"):
                cond = event["condition"]
                iri = f" ({cond['iri']})" if cond.get("iri") else ""
                detail(indent, f"condition: {cond.get('description')}{iri}", why)
            if event.get("elements"):
                detail(indent, "elements: " + ", ".join(event["elements"]), why)
            summary = event.get("summary") or []
            for change in summary[:max_changes]:
                detail(indent, f"wm {change}", "cyan")
            if len(summary) > max_changes:
                detail(indent, f"wm … and {len(summary) - max_changes} more changes", "cyan")
        elif kind == "wm_change":
            line = Text(f"  {event['sim_time']:>8.3f}s  {'':>8}  ", style="cyan")
            line.append("world model changed outside any skill: " + "; ".join(event.get("summary") or []))
            lines.append(line)
        elif kind == "task_end":
            mark, style = MARKS.get(event["status"], ("?", "white"))
            counts = (event.get("summary") or {}).get("skills", {})
            end = Text(f"{mark} task {event['status']}", style=f"bold {style}")
            end.append(
                f"  {event.get('ticks', '?')} ticks, {event.get('sim_seconds', 0):.3f} s "
                f"{'simulated' if head.get('clock', 'simulated') == 'simulated' else 'on the clock'}, "
                f"{event.get('wall_seconds', 0):.3f} s wall; {counts_text(counts)}",
                style="dim",
            )
            lines.append(end)
            failure = event.get("failure")
            if failure:
                lines.append(
                    Text(f"  {failure['skill']} [{failure.get('kind')}] {failure.get('message', '')}", style=style)
                )
    if events[-1]["event"] != "task_end":
        lines.append(Text("… the trace has no task_end: the run was killed or is still going", style="yellow"))
    return Group(*lines)
