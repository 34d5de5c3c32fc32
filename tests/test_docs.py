"""The README and ``docs/`` say what is true, so they cannot drift from the code:

- every Python snippet runs (from a folder laid out like the repository's root);
- a block marked ``<!-- file: PATH -->`` is that file of the repository, word for word, and one
  marked ``<!-- part of: PATH -->`` is a part of it (the README shows the tutorial plugin and two
  task files this way; their own tests run them);
- every ``$ skiros ...`` line of a ``console`` block prints what the block shows below it (wall
  times and planner milliseconds aside; ``…`` stands for any text);
- the README's list of commands is every command and sub-command of ``skiros --help``;
- every relative link points to a file that exists (and a heading of it, for an anchor).
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import typer

from skiros.cli import build_app, common, main
from tests.conftest import REPO

README = REPO / "README.md"
DOCS = [README, *sorted((REPO / "docs").glob("*.md"))]
#: its snippets build on the plugin its first steps make and install: tests/test_tutorial.py runs them in order
TUTORIAL = REPO / "docs" / "tutorial.md"
#: folders a snippet may read, linked into the folder it runs in
SNIPPET_FOLDERS = ("ontology", "tasks", "examples")

_FENCE = re.compile(r"^```(\S*)\s*$")
_MARKER = re.compile(r"^<!--\s*(file|part of):\s*(\S+)\s*-->\s*$")
#: a Python snippet that runs beside a world-model server (``<!-- beside: wm serve SCENE WORLD -->``) or a
#: simulation (``<!-- beside: sim serve TASK_OR_SCENE WORLD -->``)
_BESIDE = re.compile(r"^<!--\s*beside:\s*(wm|sim) serve\s+(\S+)\s+(\S+)\s*-->\s*$")
_ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")
_LINK = re.compile(r"\]\(([^)\s]+)\)")


@dataclass(frozen=True)
class Block:
    """A fenced code block of a Markdown file."""

    doc: Path
    line: int  # of the opening fence, 1-based
    lang: str
    text: str
    marker: tuple[str, str] | None  # ("file" | "part of", path) from the line before the fence
    beside: tuple[str, str, str] | None = None  # (wm | sim, scene, world) of the server a snippet talks to

    @property
    def id(self) -> str:
        return f"{self.doc.relative_to(REPO)}:{self.line}"


def code_blocks(doc: Path) -> list[Block]:
    """The fenced blocks of ``doc`` (fences of three backticks, not nested)."""
    lines = doc.read_text(encoding="utf-8").splitlines()
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        opening = _FENCE.match(lines[i])
        if not opening:
            i += 1
            continue
        end = next(j for j in range(i + 1, len(lines)) if lines[j].startswith("```"))
        previous = _MARKER.match(lines[i - 1]) if i > 0 else None
        marker = (previous.group(1), previous.group(2)) if previous else None
        server = _BESIDE.match(lines[i - 1]) if i > 0 else None
        beside = (server.group(1), server.group(2), server.group(3)) if server else None
        text = "\n".join(lines[i + 1 : end]) + "\n"
        blocks.append(Block(doc, i + 1, opening.group(1), text, marker, beside))
        i = end + 1
    return blocks


ALL_BLOCKS = [block for doc in DOCS for block in code_blocks(doc)]
SNIPPETS = [b for b in ALL_BLOCKS if b.lang == "python" and b.marker is None and b.doc != TUTORIAL]
MARKED = [b for b in ALL_BLOCKS if b.marker is not None]
CONSOLES = [b for b in ALL_BLOCKS if b.lang == "console" and b.doc != TUTORIAL]


@pytest.fixture
def repo_like(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A working folder with the repository's ontology, tasks and examples (``out/`` is its own)."""
    for name in SNIPPET_FOLDERS:
        (tmp_path / name).symlink_to(REPO / name, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_docs_have_snippets_and_the_readme_shows_only_checked_blocks() -> None:
    readme = [b for b in ALL_BLOCKS if b.doc == README]
    assert SNIPPETS and MARKED and CONSOLES
    unchecked = [b.id for b in readme if b.lang not in ("python", "console", "") and b.marker is None]
    assert not unchecked, f"README blocks neither run nor marked as a file of the repository: {unchecked}"


@pytest.mark.parametrize("block", SNIPPETS, ids=lambda b: b.id)
def test_python_snippet_runs(block: Block, repo_like: Path, request: pytest.FixtureRequest) -> None:
    if "tut:" in block.text:  # the tutorial plugin, installed as its own package
        request.getfixturevalue("monkeypatch").syspath_prepend(str(request.getfixturevalue("tutorial_plugin_site")))
    text = block.text
    if block.beside is not None:  # the documented port (7447, 7448) becomes the free one the test's server took
        from tests.remote.conftest import ServerProcess, SimProcess

        kind, scene, world = block.beside
        server = (ServerProcess if kind == "wm" else SimProcess)(scene, world=world).start()
        request.addfinalizer(server.stop)
        text = text.replace("127.0.0.1:7447" if kind == "wm" else "127.0.0.1:7448", f"127.0.0.1:{server.port}")
    code = compile(text, block.id, "exec")
    exec(code, {"__name__": "__snippet__"})


@pytest.mark.parametrize("block", MARKED, ids=lambda b: b.id)
def test_marked_block_is_the_repository_file(block: Block) -> None:
    kind, path = block.marker or ("", "")
    content = (REPO / path).read_text(encoding="utf-8")
    if kind == "file":
        assert block.text == content, f"{block.id} differs from {path}"
    else:
        assert block.text in content, f"{block.id} is not a part of {path}"


def _pattern(expected: str) -> re.Pattern[str]:
    """An expected output line as a pattern: ``…`` is any text, wall times and milliseconds any number."""
    parts = [re.escape(part) for part in expected.rstrip().split("…")]
    pattern = ".*".join(parts)
    pattern = re.sub(r"\d+\\\.\d+\\ s\\ wall", r"[0-9.]+\\ s\\ wall", pattern)
    pattern = re.sub(r"(?<![\d.])\d+\\ ms", r"\\d+\\ ms", pattern)
    return re.compile(pattern + r"\Z")


def _console_commands(block: Block) -> list[tuple[list[str], list[str]]]:
    """The ``$ skiros ...`` commands of a console block with the lines shown below each."""
    commands: list[tuple[list[str], list[str]]] = []
    for line in block.text.splitlines():
        if line.startswith("$ "):
            words = shlex.split(line[2:])
            assert words[0] == "skiros", f"{block.id}: only skiros commands are run: {line}"
            commands.append((words[1:], []))
        elif commands:
            commands[-1][1].append(line)
    return commands


@pytest.mark.parametrize("block", CONSOLES, ids=lambda b: b.id)
def test_console_block_prints_what_it_shows(
    block: Block, repo_like: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("COLUMNS", "4000")
    for console in (common.console, common.err_console):
        monkeypatch.setattr(console, "width", 4000)
    commands = _console_commands(block)
    assert commands, f"{block.id}: no $ skiros command"
    for args, expected in commands:
        capsys.readouterr()
        try:
            main(args)
        except SystemExit as exc:
            assert exc.code in (0, None), f"skiros {' '.join(args)} exited with {exc.code}: {capsys.readouterr()}"
        out = _ANSI.sub("", capsys.readouterr().out).replace(f"{REPO}/", "")
        actual = [line.rstrip() for line in out.splitlines()]
        assert len(actual) == len(expected), f"skiros {' '.join(args)} printed:\n{out}"
        for shown, printed in zip(expected, actual, strict=True):
            assert _pattern(shown).match(printed), f"{block.id}: shown {shown!r}, printed {printed!r}"


def _cli_commands(command: Any, prefix: str = "skiros") -> set[str]:
    """Every command and sub-command below ``command`` (a group has ``commands``)."""
    subcommands = getattr(command, "commands", None)
    if not subcommands:
        return {prefix}
    below = {name for word, sub in subcommands.items() for name in _cli_commands(sub, f"{prefix} {word}")}
    # a group that does something without a sub-command (skiros skills) is a command too
    return below | {prefix} if getattr(command, "invoke_without_command", False) else below


def test_readme_lists_every_command() -> None:
    listed = set()
    for row in re.findall(r"^\| `(skiros [^`]*)` \|", README.read_text(encoding="utf-8"), re.MULTILINE):
        words = [w for w in row.split() if re.fullmatch(r"[a-z][a-z-]*", w)]
        listed.add(" ".join(words))
    commands = _cli_commands(typer.main.get_command(build_app()))
    assert listed == commands, f"missing from the README: {commands - listed}; not commands: {listed - commands}"


def _anchors(doc: Path) -> set[str]:
    """The anchors of a Markdown file's headings, as GitHub makes them (``## The trace`` → ``the-trace``)."""
    headings = re.findall(r"^#+\s+(.*?)\s*$", doc.read_text(encoding="utf-8"), re.MULTILINE)
    return {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in headings}


@pytest.mark.parametrize("doc", [*DOCS, REPO / "ontology" / "README.md"], ids=lambda p: str(p.relative_to(REPO)))
def test_relative_links_resolve(doc: Path) -> None:
    broken = []
    for target in _LINK.findall(doc.read_text(encoding="utf-8")):
        if re.match(r"[a-z]+:", target):
            continue
        path, _, anchor = target.partition("#")
        linked = doc.parent / path if path else doc
        if not linked.exists() or (anchor and linked.suffix == ".md" and anchor not in _anchors(linked)):
            broken.append(target)
    assert not broken, f"{doc.relative_to(REPO)}: links to missing files or headings: {broken}"
