"""Plugins contribute commands (the ``skiros_cli_commands`` hook): the repository's own plugins add
``bench``, ``precompute`` and ``train-part``; a third-party plugin adds a group or a command; a
broken plugin — one that fails to import, a hook that raises, a taken name, something that is not
a command — is warned about and left out while every other command keeps working."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from skiros.cli import build_app
from skiros.cli.plugin_commands import command_names
from skiros.plugins import CliCommand, hookimpl, plugin_manager


def greet(name: str) -> None:
    """Say hello."""
    typer.echo(f"hello {name}")


class GreeterPlugin:
    @hookimpl
    def skiros_cli_commands(self):
        group = typer.Typer(help="Greetings.")
        group.command("twice")(lambda name: typer.echo(f"hello {name}, hello {name}"))
        return [CliCommand("greet", greet), CliCommand("greetings", group)]


class RudePlugin:
    """Takes a built-in name, offers a non-command and a non-callable, and one good command."""

    @hookimpl
    def skiros_cli_commands(self):
        return [CliCommand("run", greet), "wave", CliCommand("bow", 42), CliCommand("nod", greet)]


class BuggyPlugin:
    @hookimpl
    def skiros_cli_commands(self):
        raise RuntimeError("the plugin's own bug")


def app_with(*plugins: object) -> tuple[typer.Typer, list[str]]:
    """The command line with ``plugins`` only, and the warnings building it gave."""
    warnings: list[str] = []
    app = build_app(plugin_manager(entry_points=False, plugins=plugins), warn=warnings.append)
    return app, warnings


def test_a_plugin_adds_a_command_and_a_group() -> None:
    app, warnings = app_with(GreeterPlugin())
    assert warnings == []
    assert {"greet", "greetings", "run", "wm"} <= command_names(app)
    runner = CliRunner()
    result = runner.invoke(app, ["greet", "ada"])
    assert result.exit_code == 0 and result.output == "hello ada\n"
    result = runner.invoke(app, ["greetings", "twice", "ada"])
    assert result.exit_code == 0 and result.output == "hello ada, hello ada\n"
    assert "Say hello." in runner.invoke(app, ["--help"]).output


def test_what_cannot_be_added_is_warned_about_and_left_out() -> None:
    app, warnings = app_with(BuggyPlugin(), RudePlugin(), GreeterPlugin())
    assert len(warnings) == 4, warnings
    assert any("its commands failed to load (RuntimeError: the plugin's own bug)" in w for w in warnings)
    assert any("command 'run' is taken by another command" in w for w in warnings)
    assert any("'wave' is not a skiros.plugins.CliCommand" in w for w in warnings)
    assert any("command 'bow' is neither a typer.Typer nor a function" in w for w in warnings)
    assert {"nod", "greet", "greetings"} <= command_names(app) and "bow" not in command_names(app)
    # the built-in run is still the built-in one
    result = CliRunner().invoke(app, ["run", "--help"])
    assert result.exit_code == 0 and "Run a task file" in result.output


def test_the_repositorys_plugins_add_their_commands(run) -> None:
    code, out, _ = run("--help")
    assert code == 0
    for command in ("bench", "precompute", "train-part", "run", "validate"):
        assert f"│ {command} " in out, command


@pytest.fixture
def broken_site(tmp_path: Path) -> Path:
    """A folder with an installed plugin whose module fails to import."""
    dist = tmp_path / "broken_skiros_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-skiros-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[skiros]\nbroken = broken_skiros_plugin\n")
    (tmp_path / "broken_skiros_plugin.py").write_text("import a_module_that_is_not_installed\n")
    return tmp_path


def test_a_plugin_that_fails_to_import_is_reported_and_the_others_load(
    broken_site: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.syspath_prepend(str(broken_site))
    with pytest.raises(ModuleNotFoundError, match="a_module_that_is_not_installed"):
        plugin_manager()  # strict by default: a task must not run without its plugins
    failed: list[tuple[str, Exception]] = []
    pm = plugin_manager(on_error=lambda name, exc: failed.append((name, exc)))
    assert [name for name, _ in failed] == ["broken"] and isinstance(failed[0][1], ModuleNotFoundError)
    assert {"skills", "primitives", "devices", "benchmarks"} <= {pm.get_name(p) for p in pm.get_plugins()}


def test_the_command_line_survives_a_broken_plugin(broken_site: Path, tmp_path: Path) -> None:
    env = dict(os.environ, PYTHONPATH=str(broken_site), COLUMNS="200")
    skiros = Path(sys.executable).parent / "skiros"
    result = subprocess.run(
        [str(skiros), "bench", "--help"], capture_output=True, text=True, env=env, timeout=120, cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    assert "warning: plugin 'broken' failed to load (ModuleNotFoundError" in result.stderr
    assert "it is left out (its commands, skills and ontologies)" in result.stderr
    assert "Traceback" not in result.stderr
    assert "wm" in result.stdout and "kitting" in result.stdout
    script = textwrap.dedent(
        """
        from skiros.cli import app
        from skiros.cli.plugin_commands import command_names
        print(sorted(command_names(app)))
        """
    )
    names = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120, cwd=tmp_path
    )
    assert names.returncode == 0, names.stderr
    assert all(f"'{n}'" in names.stdout for n in ("bench", "precompute", "train-part", "run", "wm"))


def test_a_plugins_command_module_may_be_imported_first(tmp_path: Path) -> None:
    """The command line is built on first use, not on import of skiros.cli: a plugin's command
    module that imports skiros.cli.common, imported before it, still gets its commands added."""
    script = textwrap.dedent(
        """
        import benchmarks.cli, primitives.cli
        from skiros.cli import app
        from skiros.cli.plugin_commands import command_names
        print(sorted(command_names(app)))
        """
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "warning" not in result.stderr
    assert "'bench'" in result.stdout and "'precompute'" in result.stdout and "'train-part'" in result.stdout


def test_a_task_runs_beside_a_plugin_that_fails_to_import(broken_site: Path, tmp_path: Path) -> None:
    env = dict(os.environ, PYTHONPATH=str(broken_site), COLUMNS="200")
    skiros = Path(sys.executable).parent / "skiros"
    task = Path(__file__).parents[2] / "tasks" / "wm_pick_place.yaml"
    result = subprocess.run(
        [str(skiros), "run", str(task), "--trace", str(tmp_path / "t.jsonl")],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    assert result.stderr.count("warning: plugin 'broken' failed to load") == 1  # once, not per stage
    assert "Traceback" not in result.stderr and "✓ success" in result.stdout
