"""A task manager's runs announced on the network, for monitors in other processes.

``skiros run TASK --wm zenoh://…`` runs on a served world; :class:`RunAnnouncer` publishes the
run there (:class:`~skiros.remote.run_channel.RunPublisher`): every trace event, the operator's
prompts, and the answers to control requests from a page of ``skiros monitor --connect``
(pause, resume and preempt through the task manager's :class:`~skiros.task.RunControl`, answers
to the robot's :class:`~skiros.device.prompt_operator.PromptOperator`\\s).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from typing import Any

from skiros.device.prompt_operator import OperatorPrompt
from skiros.monitor.live_run import answer_prompt, prompt_event, prompt_operators
from skiros.remote.client import WorldClient
from skiros.remote.run_channel import RunKeys, RunPublisher, run_name
from skiros.task import RunControl, TaskManager


class RunAnnouncer:
    """Announces ``tm``'s runs as the run ``task`` of ``client``'s world (see the module docstring)."""

    def __init__(self, tm: TaskManager, client: WorldClient, task: str) -> None:
        self.tm = tm
        if tm.control is None:
            tm.control = RunControl()
        self.keys = RunKeys(client.address.world, run_name(task, client.tag))
        self.publisher = RunPublisher(client.session, self.keys, control=self._control).start()
        self.operators = prompt_operators(tm)
        self._cancel: list[Callable[[], None]] = [
            operator.listen(functools.partial(self._prompted, operator.name)) for operator in self.operators
        ]

    @property
    def run(self) -> str:
        return self.keys.run

    def on_event(self, event: dict[str, Any]) -> None:
        """The trace listener (hand it to :meth:`TaskManager.run <skiros.task.TaskManager.run>`)."""
        self.publisher.post(event)

    def _prompted(self, operator: str, prompt: OperatorPrompt) -> None:
        self.publisher.post(prompt_event(prompt, operator))

    def _control(self, request: Mapping[str, Any]) -> Mapping[str, Any]:
        control, kind = self.tm.control, request["type"]
        if control is None:  # set in __init__; a caller may have taken it away
            raise ValueError("this run takes no control requests")
        if kind == "pause":
            control.pause()
            self.publisher.post({"event": "run", "paused": True, "status": "paused"})
        elif kind == "resume":
            control.resume()
            self.publisher.post({"event": "run", "paused": False, "status": "running"})
        elif kind == "preempt":
            control.preempt(str(request.get("reason") or "preempted from a remote monitor"))
            for operator in self.operators:
                operator.cancel_all()
        elif kind == "answer":
            if "prompt" not in request or "answer" not in request:
                raise ValueError("answer needs 'prompt' and 'answer'")
            answer_prompt(self.operators, request["prompt"], request["answer"])
        else:
            raise ValueError(f"'{kind}' is not a run control request (pause, resume, preempt, answer)")
        return {"run": self.run, "done": kind}

    def close(self) -> None:
        for cancel in self._cancel:
            cancel()
        self._cancel = []
        self.publisher.close()
