"""An operator answered from elsewhere: each question waits as a prompt until a front end
(the monitor's page, ``operator: web``) answers it.

:meth:`PromptOperator.ask` posts an :class:`OperatorPrompt`, tells the listeners, and blocks
the asking thread (the robot waits, as with a person at a console) until :meth:`PromptOperator.answer` is
called with the prompt's id — from any thread — or :meth:`PromptOperator.cancel_all` gives up (``abort``).
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from skiros.device.interfaces import Operator, OperatorReport


@dataclass
class OperatorPrompt:
    """One question waiting for its answer."""

    id: int
    report: OperatorReport
    answer: str | None = None
    done: threading.Event = field(default_factory=threading.Event, repr=False)


#: called with a prompt when it is posted, and again when it is answered
PromptListener = Callable[[OperatorPrompt], None]


class PromptOperator(Operator):
    """Questions wait as prompts until :meth:`PromptOperator.answer`; ``on_answer(report, answer)`` runs
    before the robot goes on (a simulation lets its stand-in person act on a ``continue``)."""

    def __init__(
        self, name: str = "operator", *, on_answer: Callable[[OperatorReport, str], None] | None = None
    ) -> None:
        super().__init__(name)
        self.on_answer = on_answer
        self.reports: list[OperatorReport] = []
        self._pending: dict[int, OperatorPrompt] = {}
        self._listeners: list[PromptListener] = []
        self._ids = itertools.count(1)
        self._lock = threading.Lock()

    def listen(self, listener: PromptListener) -> Callable[[], None]:
        """Call ``listener`` on every posted and answered prompt; returns the function that stops it."""
        with self._lock:
            self._listeners.append(listener)

        def stop() -> None:
            with self._lock:
                if listener in self._listeners:
                    self._listeners.remove(listener)

        return stop

    def pending(self) -> list[OperatorPrompt]:
        """The prompts waiting for an answer, oldest first."""
        with self._lock:
            return sorted(self._pending.values(), key=lambda p: p.id)

    def ask(self, report: OperatorReport) -> str:
        prompt = OperatorPrompt(next(self._ids), report)
        with self._lock:
            self.reports.append(report)
            self._pending[prompt.id] = prompt
        self._tell(prompt)
        prompt.done.wait()
        answer = prompt.answer or "abort"
        if self.on_answer is not None:
            self.on_answer(report, answer)
        return answer

    def answer(self, prompt_id: int, answer: str) -> None:
        """Answer a waiting prompt; ``ValueError`` for an unknown id or an answer that is not one
        of :attr:`skiros.device.interfaces.Operator.ANSWERS`."""
        if answer not in self.ANSWERS:
            raise ValueError(f"an operator answers {' or '.join(self.ANSWERS)}, not {answer!r}")
        with self._lock:
            prompt = self._pending.pop(prompt_id, None)
        if prompt is None:
            raise ValueError(f"no operator prompt {prompt_id} is waiting")
        prompt.answer = answer
        self._tell(prompt)
        prompt.done.set()

    def cancel_all(self) -> None:
        """Answer every waiting prompt with ``abort`` (the front end went away, the run stops)."""
        for prompt in self.pending():
            self.answer(prompt.id, "abort")

    def release(self) -> None:
        self.cancel_all()

    def _tell(self, prompt: OperatorPrompt) -> None:
        with self._lock:
            listeners = list(self._listeners)
        for listener in listeners:
            listener(prompt)
