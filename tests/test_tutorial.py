"""``docs/tutorial.md`` runs as written, in the order it is written, in an empty folder:

- its ``shell`` sessions: each ``$ skiros …`` line runs and prints what the block shows below it
  (``…`` alone on a line stands for any lines, inside a line for any text; wall times and
  planner milliseconds may differ); ``$ pip install -e DIR`` makes ``DIR`` an installed
  distribution (its ``.dist-info`` with the entry point, as pip writes it); ``$ pytest DIR`` runs
  that package's tests in-process;
- its Python snippets (``python`` blocks without a marker) run;
- a block marked ``<!-- part of: PATH -->`` or ``<!-- file: PATH -->`` is (a part of) that file of
  the repository, and the repository's ``examples/cell`` is exactly what ``skiros new plugin cell``
  makes, so the tutorial, the example and the templates cannot drift apart.
"""

from __future__ import annotations

import re
import shlex
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from skiros.cli import common, main
from skiros.cli.scaffold import new_plugin
from tests.cli.test_scaffold import fake_install
from tests.conftest import REPO

TUTORIAL = REPO / "docs" / "tutorial.md"
EXAMPLE = REPO / "examples" / "cell"
_FENCE = re.compile(r"^```(\S*)\s*$")
_MARKER = re.compile(r"^<!--\s*(file|part of):\s*(\S+)\s*-->\s*$")
_ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


@dataclass(frozen=True)
class Block:
    line: int
    lang: str
    text: str
    marker: tuple[str, str] | None


def blocks() -> list[Block]:
    lines = TUTORIAL.read_text(encoding="utf-8").splitlines()
    found, i = [], 0
    while i < len(lines):
        opening = _FENCE.match(lines[i])
        if not opening:
            i += 1
            continue
        end = next(j for j in range(i + 1, len(lines)) if lines[j].startswith("```"))
        marker = _MARKER.match(lines[i - 1]) if i else None
        text = "\n".join(lines[i + 1 : end]) + "\n"
        found.append(Block(i + 1, opening.group(1), text, (marker.group(1), marker.group(2)) if marker else None))
        i = end + 1
    return found


BLOCKS = blocks()


def _line_pattern(expected: str) -> re.Pattern[str]:
    pattern = ".*".join(re.escape(part) for part in expected.split("…"))
    pattern = re.sub(r"\d+\\\.\d+\\ s\\ wall", r"[0-9.]+\\ s\\ wall", pattern)
    pattern = re.sub(r"(?<![\d.])\d+\\ ms", r"\\d+\\ ms", pattern)
    return re.compile(pattern + r"\Z")


def matches(expected: list[str], actual: list[str]) -> bool:
    """Whether ``actual`` lines are what ``expected`` shows (a line ``…`` is any lines)."""
    if not expected:
        return not actual
    if expected[0] == "…":
        return any(matches(expected[1:], actual[i:]) for i in range(len(actual) + 1))
    return bool(actual) and bool(_line_pattern(expected[0]).match(actual[0])) and matches(expected[1:], actual[1:])


def sessions(block: Block) -> Iterator[tuple[list[str], list[str]]]:
    """The commands of a shell block with the lines shown below each."""
    command: list[str] | None = None
    shown: list[str] = []
    for line in block.text.splitlines():
        if line.startswith("$ "):
            if command is not None:
                yield command, shown
            command, shown = shlex.split(line[2:]), []
        else:
            shown.append(line.rstrip())
    if command is not None:
        yield command, shown


def test_the_tutorial_has_sessions_snippets_and_file_parts() -> None:
    kinds = {b.lang for b in BLOCKS if b.marker is None}
    assert {"shell", "python"} <= kinds
    assert any(b.marker for b in BLOCKS)
    unchecked = [b.line for b in BLOCKS if b.marker is None and b.lang not in ("shell", "python")]
    assert unchecked == [], f"blocks neither run nor marked as a file of the repository, at lines {unchecked}"


@pytest.mark.parametrize("block", [b for b in BLOCKS if b.marker], ids=lambda b: f"tutorial.md:{b.line}")
def test_a_marked_block_is_the_repository_file(block: Block) -> None:
    kind, path = block.marker or ("", "")
    content = (REPO / path).read_text(encoding="utf-8")
    assert block.text == content if kind == "file" else block.text in content, f"line {block.line}: not {path}"


def test_the_example_is_what_skiros_new_plugin_makes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("skiros.cli.scaffold.importlib.util.find_spec", lambda name: None)  # cell may be installed
    made = new_plugin("cell", tmp_path)
    ignored = ("__pycache__", ".egg-info", ".pytest_cache", "/out/")
    files = {
        str(p.relative_to(EXAMPLE))
        for p in EXAMPLE.rglob("*")
        if p.is_file() and not any(part in str(p) for part in ignored)
    }
    assert files == {str(p.relative_to(made)) for p in made.rglob("*") if p.is_file()}
    for name in files:
        assert (EXAMPLE / name).read_text(encoding="utf-8") == (made / name).read_text(encoding="utf-8"), name


@pytest.fixture
def wide(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "4000")
    for console in (common.console, common.err_console):
        monkeypatch.setattr(console, "width", 4000)


def test_the_tutorial_runs_as_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], wide: None
) -> None:
    monkeypatch.chdir(tmp_path)  # an empty folder: the first session makes the plugin in it
    try:
        for block in BLOCKS:
            if block.marker is not None:
                continue
            if block.lang == "python":
                exec(compile(block.text, f"tutorial.md:{block.line}", "exec"), {"__name__": "__tutorial__"})
                continue
            for command, shown in sessions(block):
                where = f"tutorial.md:{block.line}: $ {shlex.join(command)}"
                if command[:3] == ["pip", "install", "-e"]:
                    fake_install(Path(command[3]))
                    monkeypatch.syspath_prepend(str(Path(command[3]).resolve()))
                    continue
                if command[0] == "pytest":
                    project = Path(command[1]).resolve()
                    code = pytest.main(
                        [str(project / "tests"), "-q", "-p", "no:cacheprovider", "--rootdir", str(project)]
                    )
                    assert code == 0, where
                    capsys.readouterr()
                    continue
                assert command[0] == "skiros", f"{where}: only skiros, pip install -e and pytest are run"
                capsys.readouterr()
                try:
                    main(command[1:])
                except SystemExit as exc:
                    assert exc.code in (0, None), f"{where} exited with {exc.code}: {capsys.readouterr()}"
                printed = capsys.readouterr()
                actual = [line.rstrip() for line in _ANSI.sub("", printed.out).splitlines()]
                assert matches(shown, actual), f"{where} printed:\n" + "\n".join(actual) + f"\n{printed.err}"
    finally:
        for module in [m for m in sys.modules if m == "cell" or m.startswith("cell.") or m == "test_cell"]:
            del sys.modules[module]
