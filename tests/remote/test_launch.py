"""``skiros launch``: bad deployment files are refused with file, line and key before anything starts; a
component that fails to start or dies stops the deployment, named; a deployment runs its task to the
end and leaves nothing running; Ctrl-C stops every component. Every wait is bounded."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from skiros.cli import main
from skiros.remote.deployment import load_deployment, port_in_use
from skiros.remote.launch import EXIT_FAILED, EXIT_INTERRUPTED, Launcher, LaunchResult
from skiros.task import TaskFileError, read_trace
from tests.remote.conftest import free_port, wait_until

pytestmark = pytest.mark.timeout(240)

REPO = Path(__file__).resolve().parents[2]
WM_GOAL = REPO / "tasks" / "wm_goal.yaml"
SIM_MOVE_GRASP = REPO / "tasks" / "sim_move_grasp.yaml"


def deployment(tmp_path: Path, body: str, port: int | None = None) -> Path:
    path = tmp_path / "deployment.yaml"
    port = port or free_port()
    path.write_text(f"name: test\nworld: zenoh://127.0.0.1:{port}/lab\n{body}", encoding="utf-8")
    return path


WM = "  wm: {kind: wm, scene: kitting_lab.ttl}\n"
ARM = '  arm: {kind: skills, robot: ":robot", subsystem: arm}\n'


@pytest.mark.parametrize(
    ("body", "line", "message"),
    [
        (
            "components:\n  wm: {kind: wm, scene: kitting_lab.ttl}\n  arm: {kind: skill, robot: ':robot'}\n",
            5,
            "components.arm.kind: must be one of wm, sim, skills, monitor, task, got 'skill' (did you mean 'skills'?)",
        ),
        ("components:\n  wm: {kind: wm, scene: nowhere.ttl}\n", 4, "components.wm.scene: no scene 'nowhere.ttl'"),
        ("components:\n  wm: {kind: wm}\n", 4, "components.wm: the wm component needs the key 'scene'"),
        (
            "components:\n  wm: {kind: wm, scene: kitting_lab.ttl, colour: red}\n",
            4,
            "components.wm.colour: unknown key 'colour' in the wm component",
        ),
        (f"components:\n{WM}  order: {{kind: task, task: {WM_GOAL}}}\n", 3, "this deployment has none"),
        (f"components:\n{WM}{ARM}  order: {{kind: task, task: missing.yaml}}\n", 6, "no task file"),
        ("components: {}\n", 3, "components"),
        (
            f"components:\n{WM}  arm: {{kind: skills, robot: ':robot', subsystem: arm, sim: hall}}\n",
            5,
            "components.arm.sim: 'hall' is neither a zenoh:// address nor a sim component of the deployment "
            "(it has no component of kind sim)",
        ),
        (f"components:\n{WM}  cell: {{kind: sim, task: {SIM_MOVE_GRASP}, port: 0}}\n", 5, "components.cell.port"),
    ],
)
def test_a_bad_deployment_file_is_refused_with_its_line(tmp_path: Path, body: str, line: int, message: str) -> None:
    path = deployment(tmp_path, body)
    with pytest.raises(TaskFileError) as caught:
        load_deployment(path)
    assert message in caught.value.reason
    assert caught.value.path == str(path) and caught.value.line == line


def test_a_bad_world_address_and_a_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "d.yaml"
    path.write_text(f"world: http://127.0.0.1:7447/lab\ncomponents:\n{WM}", encoding="utf-8")
    with pytest.raises(
        TaskFileError, match=r"world: 'http://127.0.0.1:7447/lab': a world address starts with zenoh://"
    ):
        load_deployment(path)
    with pytest.raises(TaskFileError, match="no such deployment file"):
        load_deployment(tmp_path / "none.yaml")


def test_a_port_in_use_is_refused_naming_the_component(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        path = deployment(tmp_path, f"components:\n{WM}", port)
        with pytest.raises(SystemExit) as exited:
            main(["launch", str(path)])
        assert exited.value.code == 2
        err = " ".join(capsys.readouterr().err.split())
        assert f"port {port} on 127.0.0.1 is in use: the component 'wm' (wm) could not listen there" in err
        assert "Traceback" not in err
    assert not port_in_use("127.0.0.1", port)


def test_the_shipped_deployments_check(capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("wm_goal.yaml", "kitting_distributed.yaml", "shared_pallet.yaml", "fleet.yaml"):
        path = REPO / "deploy" / name
        d = load_deployment(path, check_ports=False)
        assert d.components and d.world.host == "127.0.0.1"


class Run:
    """A :class:`Launcher` run in a thread, its output collected."""

    def __init__(self, path: Path) -> None:
        self.lines: list[tuple[str, str]] = []
        self.launcher = Launcher(
            load_deployment(path), echo=lambda name, _c, line: self.lines.append((name, line)), say=self._say
        )
        self.result: LaunchResult | None = None
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _say(self, line: str) -> None:
        self.lines.append(("launch", line))

    def _run(self) -> None:
        self.result = self.launcher.run()

    def start(self) -> Run:
        self.thread.start()
        return self

    def join(self, timeout: float = 120.0) -> LaunchResult:
        self.thread.join(timeout)
        assert self.result is not None, "the launcher did not end:\n" + "\n".join(f"{n} | {x}" for n, x in self.lines)
        return self.result

    def all_ended(self) -> bool:
        return all(p.popen.poll() is not None for p in self.launcher.processes)


@pytest.fixture
def launched() -> Iterator[list[Run]]:
    runs: list[Run] = []
    yield runs
    for run in runs:  # nothing left behind, even by a failed test
        run.launcher.stop()
        run.thread.join(60)
        for process in run.launcher.processes:
            if process.popen.poll() is None:
                os.killpg(process.popen.pid, signal.SIGKILL)


def test_a_component_that_fails_to_start_stops_the_deployment_naming_it(tmp_path: Path, launched: list[Run]) -> None:
    port = free_port()
    path = deployment(
        tmp_path,
        f'components:\n{WM}  arm: {{kind: skills, robot: ":nobody", subsystem: arm}}\n'
        f"  order: {{kind: task, task: {WM_GOAL}}}\n",
        port,
    )
    run = Run(path).start()
    launched.append(run)
    result = run.join()
    assert result.code == EXIT_FAILED
    assert result.message.startswith("component 'arm' (skills) failed to start: it exited with code 2")
    assert "--robot :nobody: no such element in the world 'lab'" in result.message  # its last lines say why
    assert [p.name for p in run.launcher.processes] == ["wm", "arm"]  # the task never started
    assert run.all_ended()
    assert not port_in_use("127.0.0.1", port)  # the world-model server was stopped too


@pytest.mark.slow
def test_a_component_that_dies_stops_the_deployment_naming_it(tmp_path: Path, launched: list[Run]) -> None:
    run = Run(deployment(tmp_path, f"components:\n{WM}{ARM}")).start()
    launched.append(run)
    wait_until(lambda: ("launch", "running; Ctrl-C stops every component") in run.lines, 120, "the deployment to run")
    arm = next(p for p in run.launcher.processes if p.name == "arm")
    os.kill(arm.popen.pid, signal.SIGKILL)
    result = run.join()
    assert result.code == EXIT_FAILED and result.message.startswith("component 'arm' (skills) died with exit code -9")
    assert run.all_ended()


@pytest.mark.slow
def test_a_skill_manager_with_restarts_that_dies_is_started_again(tmp_path: Path, launched: list[Run]) -> None:
    arm = '  arm: {kind: skills, robot: ":robot", subsystem: arm, restarts: 1, offer: [common:Wait]}\n'
    run = Run(deployment(tmp_path, f"components:\n{WM}{arm}")).start()
    launched.append(run)
    wait_until(lambda: ("launch", "running; Ctrl-C stops every component") in run.lines, 120, "the deployment to run")
    first = next(p for p in run.launcher.processes if p.name == "arm")
    os.kill(first.popen.pid, signal.SIGKILL)
    again = "component 'arm' (skills) died with exit code -9: starting it again (1 of 1)"
    wait_until(lambda: ("launch", again) in run.lines, 60, "the manager to be started again")
    serving = [line for name, line in run.lines if name == "arm" and line.startswith("serving skills")]
    wait_until(lambda: len([x for n, x in run.lines if n == "arm" and x.startswith("serving skills")]) == 2, 120)
    assert serving and "(1 skills, no devices): common:Wait" in serving[0]
    second = next(p for p in run.launcher.processes if p.name == "arm")
    assert second is not first and second.restarted == 1
    os.kill(second.popen.pid, signal.SIGKILL)  # no restarts left: the deployment ends, naming it
    result = run.join()
    assert result.code == EXIT_FAILED and result.message.startswith("component 'arm' (skills) died with exit code -9")
    assert run.all_ended()


@pytest.mark.slow
def test_a_deployment_runs_its_task_and_stops_everything(tmp_path: Path) -> None:
    trace = tmp_path / "order.jsonl"
    path = deployment(tmp_path, f"components:\n{WM}{ARM}  order: {{kind: task, task: {WM_GOAL}, trace: {trace}}}\n")
    out = subprocess.run(
        [sys.executable, "-m", "skiros", "launch", str(path)], cwd=REPO, capture_output=True, text=True, timeout=200
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "every task succeeded; stopping every component" in out.stdout
    assert " wm | serving world 'lab'" in out.stdout and "order | ✓ success" in out.stdout  # prefixed output
    end = read_trace(trace)[-1]
    assert end["event"] == "task_end" and end["status"] == "success"


@pytest.mark.slow
def test_a_deployment_with_a_served_simulation_runs_its_task(tmp_path: Path) -> None:
    """The world-model server, the simulation following it, the robot's skill manager on its devices, the
    task: four processes from one file; the box ends on the dock table (as the served world says)."""
    trace, sim_port = tmp_path / "order.jsonl", free_port()
    path = deployment(
        tmp_path,
        "components:\n  wm: {kind: wm, scene: sim_cell.ttl}\n"
        f"  cell: {{kind: sim, task: {SIM_MOVE_GRASP}, port: {sim_port}}}\n"
        f'  robot: {{kind: skills, robot: ":robot", subsystem: robot, task: {SIM_MOVE_GRASP}, sim: cell}}\n'
        f"  order: {{kind: task, task: {SIM_MOVE_GRASP}, trace: {trace}}}\n",
    )
    out = subprocess.run(
        [sys.executable, "-m", "skiros", "launch", str(path)], cwd=tmp_path, capture_output=True, text=True, timeout=280
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert f"the devices served at zenoh://127.0.0.1:{sim_port}/lab" in out.stdout
    assert "order | ✓ success: 12 skill runs succeeded" in out.stdout
    placed = [e for e in read_trace(trace) if e["event"] == "skill_end" and e["skill"] == "common:OpenGripper"][-1]
    assert [":dock_table", "skiros:contain", ":box"] in placed["changes"]["added"]


@pytest.mark.slow
def test_ctrl_c_stops_every_component(tmp_path: Path) -> None:
    port = free_port()
    path = deployment(tmp_path, f"components:\n{WM}{ARM}", port)
    launcher = subprocess.Popen(
        [sys.executable, "-m", "skiros", "launch", str(path)],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: list[str] = []

    def read() -> None:
        assert launcher.stdout is not None
        lines.extend(line.rstrip() for line in launcher.stdout)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        wait_until(lambda: any("running; Ctrl-C stops" in line for line in lines), 120, "the deployment to run")
        pids = [int(line.rsplit("pid ", 1)[1]) for line in lines if "started component" in line]
        launcher.send_signal(signal.SIGINT)
        assert launcher.wait(60) == EXIT_INTERRUPTED
    finally:
        if launcher.poll() is None:
            launcher.kill()
    reader.join(10)
    assert any("interrupted (Ctrl-C)" in line for line in lines)
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in pids)
    assert not port_in_use("127.0.0.1", port)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True
