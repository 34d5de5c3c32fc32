"""The monitor of a robot in another process: a run announced over Zenoh, shown and controlled.

The world-model server runs in its own process; the task runs either in its own process
(``skiros run --wm``) or, where the test steers its ticks, in this process on a replica of its
own Zenoh session — the monitor always holds a replica and a session of its own.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from skiros.monitor.control import load_replay
from skiros.monitor.hub import MonitorHub
from skiros.monitor.remote_robot import RemoteRobot
from skiros.monitor.run_announcer import RunAnnouncer
from skiros.remote import RemoteWorldModel
from skiros.remote.run_channel import RunHistory, RunKeys, run_name
from skiros.task import TaskManager, TaskProgress
from tests.monitor.browser import chromium, needs_browser, wait_for
from tests.remote.conftest import REPO, ServerProcess, free_port, wait_until

WM_GOAL = REPO / "tasks" / "wm_goal.yaml"
#: a run of many ticks: a wait of 20 robot seconds at 50 Hz
LONG_WAIT = """
name: a long wait
scene: kitting_lab.ttl
robot: ":robot"
clock: simulated
rate: 50
sequence:
  - skill: common:Wait
    params: {duration: 20}
"""


def flushing(hub: MonitorHub, seconds: float) -> None:
    """Flush the hub for ``seconds`` (no server thread in these tests)."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        hub.flush()
        time.sleep(0.01)


def test_a_run_of_another_process_reaches_the_monitor_as_its_trace_tells_it(
    server: ServerProcess, client_factory: Callable[..., RemoteWorldModel], tmp_path: Path
) -> None:
    hub = MonitorHub()
    robot = RemoteRobot(hub, client_factory(server.url))
    trace = tmp_path / "run.jsonl"
    done = subprocess.run(
        [sys.executable, "-m", "skiros", "run", str(WM_GOAL), "--wm", server.url, "--trace", str(trace)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "announced as run stock-the-kit-" in done.stdout

    def ended() -> bool:
        hub.flush()
        return hub.state.run.get("status") not in ("idle", "running", None)

    wait_until(ended, 10.0, "the remote run's end on the monitor")
    flushing(hub, 0.2)
    replay = load_replay(trace)
    expected = replay.state_after(len(replay.events))
    assert hub.state.run["status"] == expected.run["status"] == "success", hub.state.run["message"]
    shown, traced = hub.state.tree.snapshot(), expected.tree.snapshot()
    assert shown["nodes"] and [n["id"] for n in shown["nodes"]] == [n["id"] for n in traced["nodes"]]
    assert shown["status"] == traced["status"]
    assert len(hub.state.timeline.snapshot()["bars"]) == len(expected.timeline.snapshot()["bars"]) > 0
    # the world tab follows the replica's commits: the compressor is in compartment B there
    compressor = next(e for e in hub.state.world.summaries() if e["id"].endswith("compressor_1"))
    assert compressor["parent"].endswith("compartment_b")
    robot.close()


def slow_ticks(progress: TaskProgress) -> None:
    time.sleep(0.05)


def test_pause_resume_and_preempt_from_a_monitor_of_another_session(
    server: ServerProcess, client_factory: Callable[..., RemoteWorldModel], tmp_path: Path
) -> None:
    task_file = tmp_path / "long_wait.yaml"
    task_file.write_text(LONG_WAIT)
    tm, task = TaskManager.from_task_file(task_file, wm=client_factory(server.url))
    announcer = RunAnnouncer(tm, tm.wm.client, task.name)  # type: ignore[attr-defined]
    hub = MonitorHub()
    robot = RemoteRobot(hub, client_factory(server.url), run=announcer.run)
    ticks: list[int] = []
    result: dict[str, Any] = {}

    def on_tick(progress: TaskProgress) -> None:
        ticks.append(progress.ticks)
        slow_ticks(progress)

    worker = threading.Thread(
        target=lambda: result.update(report=tm.run(task, on_event=announcer.on_event, on_tick=on_tick)), daemon=True
    )
    worker.start()
    try:
        wait_until(lambda: len(ticks) >= 3, 60.0, "the run's first ticks")
        wait_until(lambda: (hub.flush(), robot.run)[1] == announcer.run, 10.0, "the monitor to follow the run")
        robot.control({"type": "pause"})
        assert tm.control is not None and tm.control.paused
        time.sleep(0.3)
        paused_at = len(ticks)
        time.sleep(0.5)
        assert len(ticks) == paused_at  # no tick while paused
        wait_until(lambda: (hub.flush(), hub.state.run.get("paused"))[1] is True, 5.0, "the pause on the page")
        robot.control({"type": "resume"})
        wait_until(lambda: len(ticks) > paused_at, 10.0, "ticks after the resume")
        robot.control({"type": "preempt"})
        worker.join(30.0)
        assert not worker.is_alive()
        report = result["report"]
        assert (
            not report.ok and report.failure is not None and "preempted from a remote monitor" in report.failure.message
        )
        wait_until(lambda: (hub.flush(), hub.state.run.get("status"))[1] == "failure", 10.0, "the preempted end")
    finally:
        tm.control.preempt("test over") if tm.control else None
        worker.join(30.0)
        robot.close()
        announcer.close()
        tm.close()


def test_a_run_whose_process_goes_before_its_end_is_shown_lost(
    server: ServerProcess, client_factory: Callable[..., RemoteWorldModel]
) -> None:
    hub = MonitorHub()
    robot = RemoteRobot(hub, client_factory(server.url))
    writer = client_factory(server.url)
    from skiros.remote.run_channel import RunPublisher

    publisher = RunPublisher(writer.client.session, RunKeys("lab", "vanishing-1"), control=dict).start()
    publisher.post({"event": "run", "status": "running", "message": "ticking"})
    wait_until(lambda: (hub.flush(), hub.state.run.get("status"))[1] == "running", 10.0, "the run on the page")
    publisher.close()  # its token goes before any task_end
    wait_until(lambda: (hub.flush(), hub.state.run.get("status"))[1] == "lost", 10.0, "the run shown lost")
    assert "vanishing-1" in hub.state.run["message"]
    robot.close()


def test_control_requests_that_cannot_be_done_say_why(
    server: ServerProcess, client_factory: Callable[..., RemoteWorldModel]
) -> None:
    tm, task = TaskManager.from_task_file(WM_GOAL, wm=client_factory(server.url))
    announcer = RunAnnouncer(tm, tm.wm.client, task.name)  # type: ignore[attr-defined]
    robot = RemoteRobot(MonitorHub(), client_factory(server.url), run=announcer.run)
    try:
        wait_until(lambda: robot.run == announcer.run, 10.0, "the monitor to follow the run")
        for request, words in (
            ({"type": "answer", "prompt": 7, "answer": "continue"}, "no operator prompt 7 is waiting"),
            ({"type": "jump"}, "'jump' is not a run control request"),
            ({"type": "pause", "speed": 2}, "unknown field(s) speed"),
        ):
            try:
                robot.control(request)
            except Exception as exc:  # the remote refusal, raised here
                assert words in str(exc)
            else:
                raise AssertionError(f"{request} was accepted")
    finally:
        robot.close()
        announcer.close()
        tm.close()


def test_the_history_folds_statuses_and_starts_at_the_last_task_start() -> None:
    history = RunHistory(limit=4)
    history.add(1, {"event": "task_start", "task": "a"})
    history.add(2, {"event": "status", "nodes": {"n1": "running"}})
    history.add(3, {"event": "status", "nodes": {"n2": "running", "n1": "success"}})
    assert history.items == [
        [1, {"event": "task_start", "task": "a"}],
        [3, {"event": "status", "nodes": {"n1": "success", "n2": "running"}}],
    ]
    for seq in range(4, 8):
        history.add(seq, {"event": "skill_start", "n": seq})
    assert history.items[0][0] == 1 and len(history.items) == 4 and history.dropped == 2
    history.add(8, {"event": "task_start", "task": "b"})
    assert history.items == [[8, {"event": "task_start", "task": "b"}]] and history.dropped == 0


def test_run_names_and_tokens() -> None:
    assert run_name("stock the kit", "ab12cd34") == "stock-the-kit-ab12cd34"
    assert run_name("ü/*?", "x1") == "run-x1"
    keys = RunKeys("lab", "stock-the-kit-ab12cd34")
    assert RunKeys.from_token(keys.alive) == keys
    assert RunKeys.from_token("skiros/lab/alive/wm") is None


def test_monitor_connect_bad_input(cli: Callable[..., tuple[int, str, str]]) -> None:
    code, _, err = cli("monitor", "--connect", f"zenoh://127.0.0.1:{free_port()}/lab", "--port", "0")
    assert code == 2 and "error:" in err and "Traceback" not in err
    code, _, err = cli("monitor", "--run-name", "x")
    assert code == 2 and "--run-name needs --connect" in err
    code, _, err = cli("monitor", "--connect", "http://127.0.0.1/lab", "--port", "0")
    assert code == 2 and "zenoh://" in err


@pytest.mark.slow
@needs_browser
def test_skiros_monitor_connect_shows_and_stops_a_run_of_another_process_in_a_browser(
    server: ServerProcess, tmp_path: Path
) -> None:
    task_file = tmp_path / "long_wait.yaml"
    task_file.write_text(LONG_WAIT.replace("clock: simulated", "clock: wall").replace("duration: 20", "duration: 60"))
    monitor = subprocess.Popen(
        [sys.executable, "-m", "skiros", "monitor", "--connect", server.url, "--port", "0"],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    run: subprocess.Popen[str] | None = None
    try:
        assert monitor.stdout is not None
        url = next(line.split()[1] for line in monitor.stdout if line.startswith("monitor "))
        run = subprocess.Popen(
            [sys.executable, "-m", "skiros", "run", str(task_file), "--wm", server.url, "--trace", "/dev/null"],
            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        with chromium(tmp_path) as driver:
            driver.get(url)

            def run_status() -> str:
                return driver.execute_script("return document.getElementById('run-status').dataset.status")

            wait_for(lambda: run_status() == "running", 60, "the remote run on the page")
            wait_for(
                lambda: driver.execute_script(
                    "return [...document.querySelectorAll('.node-row')].some(r => r.dataset.status === 'running')"
                ),
                20,
                "the running Wait in the tree",
            )
            driver.find_element("id", "btn-pause").click()
            wait_for(lambda: run_status() == "paused", 20, "the pause, from the run's process")
            driver.find_element("id", "btn-resume").click()
            wait_for(lambda: run_status() == "running", 20, "the resume")
            driver.find_element("id", "btn-preempt").click()
            output, _ = run.communicate(timeout=60)
            assert run.returncode == 1 and "preempted from a remote monitor" in output, output
            wait_for(lambda: run_status() == "failure", 20, "the run's end on the page")
    finally:
        for process in (run, monitor):
            if process is not None and process.poll() is None:
                process.terminate()
                try:
                    process.wait(10)
                except subprocess.TimeoutExpired:
                    process.kill()


def test_read_only_users_follow_a_run_but_cannot_control_it(
    server_factory: Callable[..., ServerProcess], client_factory: Callable[..., RemoteWorldModel], tmp_path: Path
) -> None:
    users = tmp_path / "users.txt"
    users.write_text("writer:w-secret\nreader:r-secret\n")
    server = server_factory(args=("--auth", str(users), "--read-only", "reader"))
    writer = client_factory(f"zenoh://writer:w-secret@127.0.0.1:{server.port}/lab")
    task_file = tmp_path / "long_wait.yaml"
    task_file.write_text(LONG_WAIT)
    tm, task = TaskManager.from_task_file(task_file, wm=writer)
    announcer = RunAnnouncer(tm, writer.client, task.name)
    hub = MonitorHub()
    reader = RemoteRobot(hub, client_factory(f"zenoh://reader:r-secret@127.0.0.1:{server.port}/lab", timeout=1.0))
    try:
        announcer.on_event({"event": "run", "status": "running", "message": "ticking"})
        wait_until(lambda: (hub.flush(), hub.state.run.get("message"))[1] == "ticking", 10.0, "the reader to follow")
        try:
            reader.control({"type": "preempt"})
        except Exception as exc:
            assert "read-only users may not control runs" in str(exc)
        else:
            raise AssertionError("a read-only user preempted the run")
        assert tm.control is not None and tm.control.take_preempt() is None
    finally:
        reader.close()
        announcer.close()
        tm.close()
