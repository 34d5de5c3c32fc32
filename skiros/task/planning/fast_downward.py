"""Running Fast Downward (its driver, from the ``up-fast-downward`` wheel) on PDDL text.

unified-planning's Fast Downward engine writes its PDDL with ``PDDLWriter`` (slow on large
problems, see :mod:`~skiros.task.planning.pddl_text`) and takes one search per engine; here
the driver runs directly on :class:`~skiros.task.planning.pddl_text.PddlText`, in a
temporary folder, as its own process group that is killed when the time is up, with the
search the task asks for (:mod:`~skiros.task.planning.search`). An anytime search writes
``plan.1``, ``plan.2``… as it improves; all of them come back, best last.

Exit codes are Fast Downward's (https://www.fast-downward.org/latest/documentation/exit-codes/).
"""

from __future__ import annotations

import importlib.resources
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path

from skiros.task.planning.pddl_text import PddlText
from skiros.task.planning.validator import Step

#: the translator's invariant synthesis off: see :mod:`skiros.task.planning.planner`
TRANSLATE_OPTIONS = ("--invariant-generation-max-candidates", "0")
_SOLVED = (0, 1, 2, 3)  # a plan, possibly with an anytime search stopped by a limit
_UNSOLVABLE = (10, 11)  # proved by the translator or the search
_INCOMPLETE = (12, 13)  # the search space is exhausted without a plan
_OUT_OF_TIME = (21, 23, 24)
_OUT_OF_MEMORY = (20, 22)


class Outcome(StrEnum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"  # proved
    EXHAUSTED = "exhausted"  # an incomplete search found nothing
    TIMEOUT = "timeout"
    ERROR = "error"


@dataclass
class Run:
    """What a run of Fast Downward gave: ``plans`` in the order found (an anytime search
    improves them), ``log`` the end of its output when it failed."""

    outcome: Outcome
    plans: list[list[Step]] = field(default_factory=list)
    exit_code: int | None = None
    log: str = ""
    seconds: float = 0.0


def driver_path() -> Path:
    """The driver script of the installed ``up-fast-downward`` wheel; FileNotFoundError if none."""
    try:
        found = importlib.resources.files("up_fast_downward").joinpath("downward/fast-downward.py")
    except ModuleNotFoundError:
        raise FileNotFoundError("the up-fast-downward package is not installed") from None
    path = Path(str(found))
    if not path.exists():
        raise FileNotFoundError(f"no Fast Downward driver at {path}")
    return path


def run(
    text: PddlText,
    search: list[str],
    timeout: float,
    *,
    translate_options: tuple[str, ...] = TRANSLATE_OPTIONS,
) -> Run:
    """Run Fast Downward on ``text`` with the driver arguments ``search`` (``--alias NAME``
    or ``--search CONFIG``), for at most ``timeout`` seconds of wall time."""
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="skiros-fd-") as tmp:
        folder = Path(tmp)
        (folder / "domain.pddl").write_text(text.domain)
        (folder / "problem.pddl").write_text(text.problem)
        command = [sys.executable, str(driver_path()), "--plan-file", "plan", "--sas-file", "output.sas"]
        alias = search[:2] if search[:1] == ["--alias"] else []
        command += [*alias, "domain.pddl", "problem.pddl", "--translate-options", *translate_options]
        if not alias:
            command += ["--search-options", *search]
        process = subprocess.Popen(
            command,
            cwd=folder,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,  # its own process group: the translator and search die with it
        )
        timed_out = False
        try:
            output, _ = process.communicate(timeout=max(timeout, 0.001))
        except subprocess.TimeoutExpired:
            timed_out = True
            _kill(process)
            output, _ = process.communicate()
        finally:
            if process.poll() is None:
                _kill(process)
                process.wait()
        plans = _plans(folder, text)
        seconds = time.perf_counter() - started
        code = process.returncode
        if plans and (timed_out or code in _SOLVED or code in _OUT_OF_TIME or code in _OUT_OF_MEMORY):
            return Run(Outcome.SOLVED, plans, code, "", seconds)
        if timed_out or code in _OUT_OF_TIME:
            return Run(Outcome.TIMEOUT, [], code, "", seconds)
        if code in _UNSOLVABLE:
            return Run(Outcome.UNSOLVABLE, [], code, "", seconds)
        if code in _INCOMPLETE:
            return Run(Outcome.EXHAUSTED, [], code, "", seconds)
        return Run(Outcome.ERROR, [], code, (output or "")[-800:], seconds)


def _kill(process: subprocess.Popen[str]) -> None:
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        process.kill()


def _plans(folder: Path, text: PddlText) -> list[list[Step]]:
    """The plan files the driver wrote (``plan``, or ``plan.1``, ``plan.2``… in order)."""
    single = folder / "plan"
    if single.exists():
        return [text.plan(single.read_text())]
    numbered = sorted((p for p in folder.glob("plan.*") if p.suffix[1:].isdigit()), key=lambda p: int(p.suffix[1:]))
    return [text.plan(p.read_text()) for p in numbered]
