"""The framework (``skiros/``) names no plugin package, not even in a string.

import-linter sees static imports only; this scan also catches ``importlib.import_module``
and ``__import__`` calls and any string literal that is (or starts with) a plugin module name
(``"devices.sim"``), which is how a framework module would reach a plugin behind the linter's back.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests.conftest import REPO

PLUGIN_PACKAGES = ("skills", "primitives", "devices", "benchmarks")
FRAMEWORK = REPO / "skiros"
IMPORT_FUNCTIONS = ("import_module", "__import__")


def _names_plugin(module: str) -> bool:
    return any(module == p or module.startswith(p + ".") for p in PLUGIN_PACKAGES)


def _call_name(call: ast.Call) -> str:
    func = call.func
    if isinstance(func, ast.Attribute):
        return func.attr
    return func.id if isinstance(func, ast.Name) else ""


def plugin_references(source: str, filename: str = "<source>") -> list[str]:
    """Every place in Python ``source`` that names a plugin package: ``file:line: what``."""
    found: list[str] = []
    import_arguments: set[int] = set()  # string arguments of import calls: reported once, with the call
    for node in ast.walk(ast.parse(source, filename)):
        if isinstance(node, ast.Import):
            found += [f"{filename}:{node.lineno}: import {a.name}" for a in node.names if _names_plugin(a.name)]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and _names_plugin(node.module or ""):
            found.append(f"{filename}:{node.lineno}: from {node.module} import ...")
        elif isinstance(node, ast.Call) and _call_name(node) in IMPORT_FUNCTIONS and node.args:
            first = node.args[0]
            if isinstance(first, ast.Constant) and isinstance(first.value, str) and _names_plugin(first.value):
                found.append(f"{filename}:{node.lineno}: {_call_name(node)}({first.value!r})")
                import_arguments.add(id(first))
        elif (
            isinstance(node, ast.Constant)
            and isinstance(node.value, str)
            and id(node) not in import_arguments
            and any(node.value.startswith(p + ".") for p in PLUGIN_PACKAGES)
        ):
            found.append(f"{filename}:{node.lineno}: the string {node.value[:60]!r}")
    return sorted(set(found))


def _framework_modules() -> list[Path]:
    return sorted(FRAMEWORK.rglob("*.py"))


def test_no_framework_module_names_a_plugin_package() -> None:
    modules = _framework_modules()
    assert len(modules) > 50  # the scan really reads the framework
    found = [ref for path in modules for ref in plugin_references(path.read_text(encoding="utf-8"), str(path))]
    assert found == []


@pytest.mark.parametrize(
    ("source", "what"),
    [
        ("import devices.sim\n", "import devices.sim"),
        ("import skills\n", "import skills"),
        ("from primitives.motion import planner\n", "from primitives.motion import ..."),
        ("import importlib\nm = importlib.import_module('devices.sim')\n", "import_module('devices.sim')"),
        ("from importlib import import_module\nimport_module('benchmarks')\n", "import_module('benchmarks')"),
        ("m = __import__('skills.kitting')\n", "__import__('skills.kitting')"),
        ('SIMULATOR = "devices.sim"\n', "the string 'devices.sim'"),
        ('def f(x):\n    return f"{x}.devices.sim"\n', None),  # not at the start: not a module name
        ('"""Docs that mention devices.sim are prose."""\n', None),
    ],
)
def test_the_scan_finds_a_plugin_named_in_a_synthetic_source(source: str, what: str | None) -> None:
    found = plugin_references(source, "synthetic.py")
    if what is None:
        assert found == []
    else:
        assert len(found) == 1 and found[0].endswith(what) and found[0].startswith("synthetic.py:")


def test_names_that_only_look_alike_are_not_plugin_references() -> None:
    source = 'import skiros.skill\nfrom . import devices\nsummary = {"skills": 3}\nnote = "skills_of: x"\n'
    assert plugin_references(source) == []
