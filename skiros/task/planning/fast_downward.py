"""Running Fast Downward — its translator and its search — on PDDL text, within a timeout.

Fast Downward's driver is a Python script that starts the translator as a second Python
process and then the search binary: two interpreters and their imports before any work, a
tenth of a second that is most of what a small problem costs (and more on a loaded machine).
Here the translator (the ``fast-downward.translate`` package that ``up-fast-downward``
requires, the same code as its driver runs) is imported once and run in a forked child of this
process, and the search binary of the ``up-fast-downward`` wheel is started directly with the
arguments of the search asked for (:mod:`~skiros.task.planning.search`; the driver's aliases
are spelled out there). Both run in a temporary folder and are killed when the time is up.
Where ``fork`` is missing the translator runs as ``python -m fast_downward.translate``.

An anytime search writes ``plan.1``, ``plan.2``… as it improves; all of them come back, best
last. Exit codes are Fast Downward's
(https://www.fast-downward.org/latest/documentation/exit-codes/).
"""

from __future__ import annotations

import importlib
import importlib.resources
import multiprocessing
import os
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

from skiros.task.planning.pddl_text import PddlText
from skiros.task.planning.validator import Step

#: the translator's invariant synthesis off: see :mod:`skiros.task.planning.planner`
TRANSLATE_OPTIONS = ("--invariant-generation-max-candidates", "0")
_SOLVED = (0, 1, 2, 3)  # a plan, possibly with an anytime search stopped by a limit
_UNSOLVABLE = (10, 11)  # proved by the translator or the search
_INCOMPLETE = (12, 13)  # the search space is exhausted without a plan
_OUT_OF_TIME = (21, 23, 24)
_TRANSLATE_ERROR, _TRANSLATE_INPUT_ERROR, _TRANSLATE_OUT_OF_MEMORY = 30, 31, 20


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


def search_binary() -> Path:
    """The search binary of the installed ``up-fast-downward`` wheel; FileNotFoundError if none."""
    try:
        root = importlib.resources.files("up_fast_downward").joinpath("downward/builds/release/bin")
    except ModuleNotFoundError:
        raise FileNotFoundError("the up-fast-downward package is not installed") from None
    binary = Path(str(root)) / ("downward.exe" if os.name == "nt" else "downward")
    if not binary.exists():
        raise FileNotFoundError(f"no Fast Downward search binary at {binary}")
    return binary


def run(
    text: PddlText,
    search: list[str],
    timeout: float,
    *,
    translate_options: tuple[str, ...] = TRANSLATE_OPTIONS,
) -> Run:
    """Translate ``text`` and search it with the search-component arguments ``search``, for
    at most ``timeout`` seconds of wall time in all."""
    started = time.perf_counter()
    deadline = started + timeout
    with tempfile.TemporaryDirectory(prefix="skiros-fd-") as tmp:
        folder = Path(tmp)
        (folder / "domain.pddl").write_text(text.domain)
        (folder / "problem.pddl").write_text(text.problem)
        code = _translate(folder, translate_options, deadline)
        if code is None:
            return Run(Outcome.TIMEOUT, seconds=time.perf_counter() - started)
        if code != 0:
            log = _read(folder / "translate.log")
            return Run(Outcome.ERROR, [], code, f"translator: {log[-800:]}", time.perf_counter() - started)
        code, output = _search(folder, search, deadline)
        plans = _plans(folder, text)
        seconds = time.perf_counter() - started
        if plans and (code is None or code in _SOLVED or code in _OUT_OF_TIME or code in (22, 24)):
            return Run(Outcome.SOLVED, plans, code, "", seconds)
        if code is None or code in _OUT_OF_TIME:
            return Run(Outcome.TIMEOUT, [], code, "", seconds)
        if code in _UNSOLVABLE:
            return Run(Outcome.UNSOLVABLE, [], code, "", seconds)
        if code in _INCOMPLETE:
            return Run(Outcome.EXHAUSTED, [], code, "", seconds)
        return Run(Outcome.ERROR, [], code, f"search: {output[-800:]}", seconds)


# -- the translator ----------------------------------------------------------------------------
def _translate(folder: Path, options: tuple[str, ...], deadline: float) -> int | None:
    """Write ``folder/output.sas``; the translator's exit code, None when the time ran out."""
    arguments = ["domain.pddl", "problem.pddl", "--sas-file", "output.sas", *options]
    if "fork" not in multiprocessing.get_all_start_methods():
        command = [sys.executable, "-m", "fast_downward.translate", *arguments]
        with open(folder / "translate.log", "w") as log:
            process = subprocess.Popen(
                command, cwd=folder, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
            )
            return _wait(process, deadline)
    main, parser = _translator()
    child = multiprocessing.get_context("fork").Process(
        target=_translate_in_child, args=(main, parser, folder, arguments), name="fast-downward-translate", daemon=True
    )
    child.start()
    child.join(max(deadline - time.perf_counter(), 0.0))
    if child.is_alive():
        child.kill()
        child.join()
        return None
    return child.exitcode


def _translator() -> tuple[Any, Any]:
    """The translator's modules, imported once per process (what its own process would redo)."""
    main = importlib.import_module("fast_downward.translate.main")
    parser = importlib.import_module("fast_downward.translate.pddl_parser")
    return main, parser


def _translate_in_child(main: Any, parser: Any, folder: Path, arguments: list[str]) -> None:
    """The translator in a forked child: its output to a log of its own (the parent's streams
    and their locks stay untouched), its outcome as the exit code."""
    code = 0
    try:
        os.chdir(folder)
        log = open("translate.log", "w", buffering=1)  # noqa: SIM115 - open until the child exits
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        sys.stdout = sys.stderr = log
        from fast_downward.translate import options  # type: ignore[import-untyped]  # no stubs

        options.set_options(arguments)
        main.main()
    except MemoryError:
        code = _TRANSLATE_OUT_OF_MEMORY
    except parser.ParseError as exc:
        print(exc)
        code = _TRANSLATE_INPUT_ERROR
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else _TRANSLATE_ERROR
    except BaseException:
        traceback.print_exc()
        code = _TRANSLATE_ERROR
    finally:
        sys.stdout.flush()
        os._exit(code)  # no cleanup of the parent's state in the child


# -- the search --------------------------------------------------------------------------------
def _search(folder: Path, search: list[str], deadline: float) -> tuple[int | None, str]:
    """Run the search binary on ``output.sas``; its exit code (None: out of time) and output."""
    command = [str(search_binary()), *search, "--internal-plan-file", "plan"]
    with open(folder / "output.sas") as sas, open(folder / "search.log", "w") as log:
        process = subprocess.Popen(
            command, cwd=folder, stdin=sas, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
        code = _wait(process, deadline)
    return code, _read(folder / "search.log")


def _wait(process: subprocess.Popen[Any], deadline: float) -> int | None:
    """The process's exit code, or None after killing it (and its group) at the deadline."""
    try:
        return process.wait(timeout=max(deadline - time.perf_counter(), 0.001))
    except subprocess.TimeoutExpired:
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError, AttributeError):
            process.kill()
        process.wait()
        return None


def _read(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except OSError:
        return ""


def _plans(folder: Path, text: PddlText) -> list[list[Step]]:
    """The plan files the search wrote (``plan``, or ``plan.1``, ``plan.2``… in order)."""
    single = folder / "plan"
    if single.exists():
        return [text.plan(single.read_text())]
    numbered = sorted((p for p in folder.glob("plan.*") if p.suffix[1:].isdigit()), key=lambda p: int(p.suffix[1:]))
    return [text.plan(p.read_text()) for p in numbered]
