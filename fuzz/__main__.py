"""``python -m fuzz [--seconds S] [--runs N] [TARGET ...]``: fuzz every target (or those named) with atheris,
each in its own process, and print inputs tried and failures per target (``make fuzz``).

Each target runs until its time budget or ``--runs`` inputs, whichever comes first; new
interesting inputs go to ``fuzz/corpus/<target>/`` (kept in the repository), a failing input to
``fuzz/crashes/`` (copy it into the corpus with its fix and a regression test). An input that
runs longer than ``--hang`` seconds is a hang. Exits 1 when any target failed.
"""

from __future__ import annotations

import argparse
import importlib
import re
import subprocess
import sys
import time

from fuzz.harness import FUZZ, REPO

TARGETS = (
    "task_file",
    "goal",
    "turtle_scene",
    "skill_description",
    "trace",
    "wm_requests",
    "monitor_messages",
    "run_control",
    "skill_requests",
)
_DONE = re.compile(r"Done (\d+) runs in (\d+) second")
_STATUS = re.compile(r"^#(\d+)\s", re.MULTILINE)


def run_target(name: str, seconds: int, runs: int | None, hang: int, max_len: int) -> tuple[int, str, float]:
    """Fuzz one target in a subprocess: (inputs tried, failure or '', wall seconds)."""
    crashes = FUZZ / "crashes"
    crashes.mkdir(exist_ok=True)
    corpus = FUZZ / "corpus" / name
    corpus.mkdir(parents=True, exist_ok=True)
    command = [
        sys.executable,
        "-m",
        f"fuzz.{name}",
        str(corpus),
        f"-max_total_time={seconds}",
        f"-timeout={hang}",
        f"-max_len={max_len}",
        f"-artifact_prefix={crashes}/{name}-",
        "-rss_limit_mb=3072",
        "-print_final_stats=1",
    ]
    if runs is not None:
        command.append(f"-runs={runs}")
    began = time.monotonic()
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True, errors="replace", check=False)
    took = time.monotonic() - began
    log = done.stderr + done.stdout
    (crashes / f"{name}.log").write_text(log[-200_000:])
    tried = _DONE.search(log)
    count = int(tried.group(1)) if tried else max((int(n) for n in _STATUS.findall(log)), default=0)
    failure = ""
    if done.returncode != 0:
        lines = [ln for ln in log.splitlines() if "ERROR" in ln or "Uncaught" in ln or "ContractBroken" in ln]
        failure = (lines[0] if lines else f"exit code {done.returncode}").strip()
    return count, failure, took


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m fuzz", description=__doc__.split("\n\n")[0])
    parser.add_argument("targets", nargs="*", help=f"targets to fuzz (default: all of {', '.join(TARGETS)})")
    parser.add_argument("--seconds", type=int, default=60, help="time budget per target")
    parser.add_argument("--runs", type=int, default=None, help="stop a target after this many inputs")
    parser.add_argument("--hang", type=int, default=10, help="seconds after which one input is a hang")
    parser.add_argument("--max-len", type=int, default=4096, help="longest input tried, in bytes")
    args = parser.parse_args()
    names = args.targets or list(TARGETS)
    unknown = [n for n in names if n not in TARGETS]
    if unknown:
        parser.error(f"unknown target(s) {', '.join(unknown)} (known: {', '.join(TARGETS)})")
    for name in names:
        importlib.import_module(f"fuzz.{name}")  # a target that does not import fails here, not in a child
    failed = 0
    print(f"{'target':<20} {'inputs':>10} {'inputs/s':>9} {'corpus':>7}  failures")
    for name in names:
        count, failure, took = run_target(name, args.seconds, args.runs, args.hang, args.max_len)
        corpus = sum(1 for _ in (FUZZ / "corpus" / name).iterdir())
        failed += bool(failure)
        rate = count / took if took else 0.0
        print(f"{name:<20} {count:>10} {rate:>9.0f} {corpus:>7}  {1 if failure else 0} {failure}", flush=True)
    print(f"{len(names)} targets, {failed} failed (logs and failing inputs in fuzz/crashes/)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
