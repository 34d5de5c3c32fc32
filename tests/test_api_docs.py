"""``make docs`` (``tools/api_docs.py``): the API reference builds, and fails on a broken
cross-reference or a pdoc warning without touching the previous reference."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

from tests.conftest import REPO

TOOL = REPO / "tools" / "api_docs.py"

GOOD = '''
"""A module whose references resolve: :class:`Thing`, :func:`~docpkg.good.make`, :class:`str`,
:class:`pathlib.Path` (another library's name, not checked)."""


class Thing:
    """Made by :func:`make`; see :meth:`Thing.name`."""

    def name(self) -> str:
        """Its name."""
        return "thing"


def make() -> Thing:
    """A new :class:`Thing`."""
    return Thing()
'''

BAD = '''
"""A module with problems."""


def lost(x: "Nowhere") -> None:  # noqa: F821
    """Calls :func:`missing_function`, returns a :class:`~docpkg.good.Gone`."""
'''


def _package(root: Path, **modules: str) -> None:
    package = root / "docpkg"
    package.mkdir()
    (package / "__init__.py").write_text('"""A package to document."""\n')
    for name, source in modules.items():
        (package / f"{name}.py").write_text(textwrap.dedent(source))


def _build(root: Path, out: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(root))
    return subprocess.run(
        [sys.executable, str(TOOL), str(out), "docpkg"], capture_output=True, text=True, env=env, timeout=120
    )


def test_the_reference_is_built_with_every_module_and_resolved_links(tmp_path: Path) -> None:
    _package(tmp_path, good=GOOD)
    out = tmp_path / "api"
    result = _build(tmp_path, out)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    assert (out / "index.html").is_file()
    page = (out / "docpkg" / "good.html").read_text()
    assert '<a href="#Thing">Thing</a>' in page
    assert '<code><a href="#make">make()</a></code>' in page  # ~docpkg.good.make shows its last part
    docstrings = re.findall(r'<div class="docstring">(.*?)</div>', page, re.DOTALL)
    assert docstrings and not [d for d in docstrings if "~" in d]


def test_a_broken_reference_or_a_pdoc_warning_fails_the_build_and_keeps_the_old_reference(tmp_path: Path) -> None:
    _package(tmp_path, good=GOOD, bad=BAD)
    out = tmp_path / "api"
    out.mkdir()
    (out / "index.html").write_text("the previous reference")
    result = _build(tmp_path, out)
    assert result.returncode == 1
    errors = result.stderr.splitlines()
    assert "error: docpkg.bad:lost: :func:`missing_function` does not resolve in the API reference" in errors
    assert "error: docpkg.bad:lost: :class:`~docpkg.good.Gone` does not resolve in the API reference" in errors
    assert any(line.startswith("error: pdoc: UserWarning:") and "Nowhere" in line for line in errors), errors
    assert errors[-1] == f"error: 3 problem(s); {out} left as it was"
    assert [p.name for p in out.iterdir()] == ["index.html"]
    assert (out / "index.html").read_text() == "the previous reference"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".api-")]  # no staging folder left
