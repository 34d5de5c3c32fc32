"""``skiros new plugin`` makes a package that passes its own tests at once, and ``skiros new
skill`` adds skills to it that load as the plugin loader loads them.

The default run generates the package, makes it visible as an installed distribution (its
``.dist-info`` with the entry point, as pip writes it) and runs the package's own tests
in-process; the slow test installs it with ``pip install -e`` into a fresh virtual environment
and runs its tests and the command line there.
"""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import tomllib
from collections.abc import Iterator
from pathlib import Path

import pytest

from skiros.cli.scaffold import ScaffoldError, new_plugin, new_skill

NAME = "scaffold_check"


def fake_install(project: Path) -> None:
    """Write the ``.dist-info`` pip would write for ``project`` (metadata and the entry point)
    into the project folder, so that the folder on ``sys.path`` is the installed package."""
    data = tomllib.loads((project / "pyproject.toml").read_text())["project"]
    dist = project / f"{data['name'].replace('-', '_')}-{data['version']}.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {data['name']}\nVersion: {data['version']}\n")
    points = "".join(f"{k} = {v}\n" for k, v in data["entry-points"]["skiros"].items())
    (dist / "entry_points.txt").write_text(f"[skiros]\n{points}")


def forget_plugin() -> None:
    """Drop the plugin's modules, as a new ``skiros`` process would not have them (the commands of
    one test run in this process, where an imported module would be reused)."""
    for module in [m for m in sys.modules if m == NAME or m.startswith(NAME + ".") or m == f"test_{NAME}"]:
        del sys.modules[module]


@pytest.fixture
def installed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A fresh ``scaffold_check`` plugin, on ``sys.path`` as if installed; its modules forgotten after."""
    project = new_plugin(NAME, tmp_path)
    fake_install(project)
    monkeypatch.syspath_prepend(str(project))
    yield project
    forget_plugin()


def test_the_made_plugin_passes_its_own_tests(installed: Path) -> None:
    made = {str(p.relative_to(installed)) for p in installed.rglob("*.*") if ".dist-info" not in str(p)}
    assert made == {
        "README.md",
        "pyproject.toml",
        f"{NAME}/__init__.py",
        f"{NAME}/plugin.py",
        f"{NAME}/scenes/cell.ttl",
        f"{NAME}/{NAME}.owl",
        f"{NAME}/skills.py",
        f"{NAME}/tasks/inspect.yaml",
        f"{NAME}/tasks/inspect_goal.yaml",
        f"tests/test_{NAME}.py",
    }
    code = pytest.main([str(installed / "tests"), "-q", "-p", "no:cacheprovider", "--rootdir", str(installed)])
    assert code == 0


def test_new_skill_adds_descriptions_and_classes_that_load(installed: Path, run) -> None:
    code, out, err = run("new", "skill", "OpenLid", "--plugin", installed, "--type", "skiros:Container")
    assert code == 0, err
    assert f"✓ added {NAME}:OpenLid:" in out
    code, out, err = run("new", "skill", "CheckTray", "--plugin", installed, "--of", f"{NAME}:OpenLid")
    assert code == 0, err
    forget_plugin()
    code, out, err = run("validate", installed / NAME / f"{NAME}.owl", "--no-reasoner")
    assert code == 0, err
    assert f"4 skill description(s) ({NAME}:CheckTray, {NAME}:Inspect, {NAME}:InspectAll, {NAME}:OpenLid) load" in out
    assert "4 implemented by installed plugins" in out
    code, out, err = run("skills")
    assert code == 0, err
    assert f"{NAME}:OpenLid  open lid  {NAME}.skills.OpenLid" in out and "the target is a container" in out
    assert f"{NAME}:CheckTray  check tray  {NAME}.skills.CheckTray · subsystem any · not for planning" in out
    assert pytest.main([str(installed / "tests"), "-q", "-p", "no:cacheprovider", "--rootdir", str(installed)]) == 0


@pytest.mark.parametrize(
    ("args", "words"),
    [
        ("plugin Bad-Name", "'Bad-Name' is not a valid plugin name"),
        ("plugin json", "'json' is already an importable module here"),
        ("plugin other_cell --prefix 9x", "'9x' is not a valid prefix"),
        ("plugin other_cell --namespace nope", "'nope' is not a namespace IRI"),
        ("skill lower", "'lower' is not a valid skill name"),
        ("skill Inspect", "already describes"),
        ("skill Fine --type Container", "--type Container: give a prefixed class name"),
        ("skill Fine --of Inspect", "--of Inspect: give a prefixed skill name"),
        ("skill Fine --type skiros:Contaner", "no class of that name in scaffold_check.owl, what it imports or"),
        ("skill Fine --type skiros:Contaner", "(did you mean skiros:Container?)"),
        (f"skill Fine --of {NAME}:Nope", f"--of {NAME}:Nope: no skill of that name"),
        ("skill Fine --of skiros:Part", "--of skiros:Part: a class, but not a skill"),
    ],
)
def test_bad_names_are_refused_and_nothing_is_written(
    installed: Path, run, tmp_path: Path, args: str, words: str
) -> None:
    before = {p: p.read_bytes() for p in installed.rglob("*") if p.is_file()}
    extra = ["--dir", str(tmp_path / "other")] if args.startswith("plugin") else ["--plugin", str(installed)]
    code, _, err = run("new", *args.split(), *extra)
    assert code == 2 and words in err, err
    assert {p: p.read_bytes() for p in installed.rglob("*") if p.is_file()} == before
    assert not (tmp_path / "other").exists() or not any((tmp_path / "other").iterdir())


def test_a_plugin_folder_that_exists_is_refused(tmp_path: Path) -> None:
    (tmp_path / NAME).mkdir()
    with pytest.raises(ScaffoldError, match="exists; choose another name or folder"):
        new_plugin(NAME, tmp_path)
    with pytest.raises(ScaffoldError, match=r"has no pyproject\.toml"):
        new_skill(tmp_path, "Fine")


@pytest.mark.slow
def test_pip_install_e_then_its_tests_and_the_command_line_pass(tmp_path: Path) -> None:
    """The user's path: a fresh virtual environment (this one's packages visible through a .pth
    file, so nothing is downloaded), ``pip install -e``, ``pytest``, ``skiros run``."""
    project = new_plugin(NAME, tmp_path / "work")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    ours = sysconfig.get_paths()["purelib"]
    Path(site, "outer_env.pth").write_text(f"import site; site.addsitedir({ours!r})\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}

    def in_venv(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([str(python), *args], capture_output=True, text=True, timeout=600, env=env, cwd=project)

    install = in_venv("-m", "pip", "install", "-q", "--no-build-isolation", "--no-deps", "-e", str(project))
    assert install.returncode == 0, install.stderr
    tests = in_venv("-m", "pytest", "-q", "-p", "no:cacheprovider")
    assert tests.returncode == 0, tests.stdout + tests.stderr
    assert "2 passed" in tests.stdout
    ran = in_venv("-m", "skiros", "run", f"{NAME}/tasks/inspect_goal.yaml", "--trace", str(tmp_path / "t.jsonl"))
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "goal: reached" in ran.stdout and "Traceback" not in ran.stderr
