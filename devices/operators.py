"""Operators the robot reports to: a console prompt, a Python callback, scripted answers.

:class:`ConsoleOperator` prints the report with rich and asks on the terminal;
:class:`CallbackOperator` hands it to a function (a GUI, a test); :class:`ScriptedOperator`
answers from a list — a benchmark's stand-in for the person who removes a wrong part and says
"continue" (its ``on_report`` hook is where a harness acts in the simulation). Every operator
keeps the reports it got (``reports``), for the task's final summary.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from skiros.device.interfaces import Operator, OperatorReport


class ScriptedOperator(Operator):
    """Answers from ``answers`` in order, then ``default``; ``on_report(report)`` runs first."""

    def __init__(
        self,
        name: str = "operator",
        answers: Iterable[str] = (),
        *,
        default: str = "continue",
        on_report: Callable[[OperatorReport], None] | None = None,
    ) -> None:
        super().__init__(name)
        self.answers = list(answers)
        self.default = _checked(default)
        self.on_report = on_report
        self.reports: list[OperatorReport] = []

    def ask(self, report: OperatorReport) -> str:
        self.reports.append(report)
        if self.on_report is not None:
            self.on_report(report)
        return _checked(self.answers.pop(0)) if self.answers else self.default


class CallbackOperator(Operator):
    """Hands each report to ``callback`` and returns its answer."""

    def __init__(self, callback: Callable[[OperatorReport], str], name: str = "operator") -> None:
        super().__init__(name)
        self.callback = callback
        self.reports: list[OperatorReport] = []

    def ask(self, report: OperatorReport) -> str:
        self.reports.append(report)
        return _checked(self.callback(report))


class ConsoleOperator(Operator):
    """Prints the report and asks on the terminal (``c``/``continue`` or ``a``/``abort``)."""

    def __init__(self, name: str = "operator", console: Any = None) -> None:
        super().__init__(name)
        from rich.console import Console

        self.console = console or Console(highlight=False, emoji=False)
        self.reports: list[OperatorReport] = []

    def ask(self, report: OperatorReport) -> str:
        from rich.markup import escape
        from rich.prompt import Prompt

        self.reports.append(report)
        where = f" at {tuple(round(v, 3) for v in report.position)}" if report.position else ""
        self.console.print(f"[bold yellow]robot stopped[/bold yellow] ({report.kind}){where}: {escape(report.message)}")
        answer = Prompt.ask("continue or abort?", choices=["c", "continue", "a", "abort"], default="c")
        return "abort" if answer.startswith("a") else "continue"


def _checked(answer: str) -> str:
    if answer not in Operator.ANSWERS:
        raise ValueError(f"operator answer {answer!r} is not one of {', '.join(Operator.ANSWERS)}")
    return answer


__all__ = ["CallbackOperator", "ConsoleOperator", "ScriptedOperator"]
