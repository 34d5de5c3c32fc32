"""Fixtures of the remote tests: world-model servers in their own processes, on free loopback ports.

Every wait is bounded in time; every server is stopped (killed if it does not stop) at teardown.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

from skiros.remote import RemoteWorldModel

REPO = Path(__file__).resolve().parents[2]
WORKER = Path(__file__).with_name("worker.py")
START_TIMEOUT = 30.0


def free_port() -> int:
    """A TCP port nobody listens on now (bind port 0, read it, release it)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(condition: Callable[[], bool], timeout: float = 5.0, what: str = "condition") -> None:
    """Poll ``condition`` every 10 ms until it holds; fail the test after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.01)


class ServerProcess:
    """``skiros wm serve`` in a subprocess; :meth:`start` returns once it printed its readiness line."""

    #: the command group (``skiros wm serve``) and the start of the line that says it serves
    group, ready_line = "wm", "serving world"

    def __init__(self, scene: str = "kitting_lab.ttl", *, world: str = "lab", args: tuple[str, ...] = ()) -> None:
        self.scene, self.world, self.args = scene, world, args
        self.port = free_port()
        self.process: subprocess.Popen[str] | None = None
        self.output: list[str] = []

    @property
    def url(self) -> str:
        return f"zenoh://127.0.0.1:{self.port}/{self.world}"

    def start(self) -> ServerProcess:
        command = [
            sys.executable,
            "-m",
            "skiros",
            self.group,
            "serve",
            self.scene,
            "--world",
            self.world,
            "--listen",
            f"tcp/127.0.0.1:{self.port}",
            *self.args,
        ]
        env = {**os.environ, "COLUMNS": "400"}
        self.output = []
        self.process = subprocess.Popen(
            command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
        )
        ready = threading.Event()

        def read(process: subprocess.Popen[str]) -> None:
            assert process.stdout is not None
            for line in process.stdout:
                self.output.append(line.rstrip("\n"))
                if line.startswith(self.ready_line):
                    ready.set()

        threading.Thread(target=read, args=(self.process,), daemon=True).start()
        deadline = time.monotonic() + START_TIMEOUT
        while not ready.wait(0.05):
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.kill()
                pytest.fail("the server did not start:\n" + "\n".join(self.output))
        return self

    def stop(self) -> int | None:
        """SIGTERM, then SIGKILL after 10 s; the exit code."""
        if self.process is None:
            return None
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(10)
        return self.process.returncode

    def kill(self) -> None:
        """SIGKILL: the server dies without closing anything."""
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait(10)


class SimProcess(ServerProcess):
    """``skiros sim serve TASK_OR_SCENE`` in a subprocess (a simulation's device server)."""

    group, ready_line = "sim", "serving the simulation"


@pytest.fixture
def server_factory() -> Iterator[Callable[..., ServerProcess]]:
    """Start servers (``server_factory(scene, world=..., args=(...))``); all are stopped at teardown."""
    started: list[ServerProcess] = []

    def start(scene: str = "kitting_lab.ttl", **options: object) -> ServerProcess:
        server = ServerProcess(scene, **options)  # type: ignore[arg-type]
        started.append(server)
        return server.start()

    yield start
    for server in started:
        server.stop()


@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> Callable[..., tuple[int, str, str]]:
    """Run ``skiros ARGS`` in this process (servers run in their own); (exit code, stdout, stderr)."""
    from skiros.cli import common, main

    for console in (common.console, common.err_console):
        monkeypatch.setattr(console, "width", 4000)

    def run(*args: str | Path) -> tuple[int, str, str]:
        capsys.readouterr()
        try:
            main([str(a) for a in args])
            code = 0
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 0
        out, err = capsys.readouterr()
        return code, out, err

    return run


@pytest.fixture
def sim_factory() -> Iterator[Callable[..., SimProcess]]:
    """Start simulations (``sim_factory(task_or_scene, world=..., args=(...))``); all are stopped at teardown."""
    started: list[SimProcess] = []

    def start(task_or_scene: str, **options: object) -> SimProcess:
        sim = SimProcess(task_or_scene, **options)  # type: ignore[arg-type]
        started.append(sim)
        return sim.start()  # type: ignore[return-value]

    yield start
    for sim in started:
        sim.stop()


@pytest.fixture
def server(server_factory: Callable[..., ServerProcess]) -> ServerProcess:
    """A kitting-lab world served in memory, for one test."""
    return server_factory()


@pytest.fixture
def client_factory() -> Iterator[Callable[..., RemoteWorldModel]]:
    """Connect replicas (``client_factory(url, timeout=...)``); all are closed at teardown."""
    opened: list[RemoteWorldModel] = []

    def connect(url: str, **options: object) -> RemoteWorldModel:
        wm = RemoteWorldModel.connect(url, **options)  # type: ignore[arg-type]
        opened.append(wm)
        return wm

    yield connect
    for wm in opened:
        wm.close()


@pytest.fixture
def start_worker() -> Iterator[Callable[..., subprocess.Popen[str]]]:
    """Start ``tests/remote/worker.py ARGS`` in the background (stdin, stdout, stderr piped); killed at teardown."""
    started: list[subprocess.Popen[str]] = []

    def start(*args: str) -> subprocess.Popen[str]:
        process = subprocess.Popen(
            [sys.executable, str(WORKER), *args],
            cwd=REPO,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        started.append(process)
        return process

    yield start
    for process in started:
        if process.poll() is None:
            process.kill()
        process.wait(10)


class SkillWorker:
    """A served skill manager in a subprocess (``tests/remote/skill_worker.py``); :meth:`start` returns
    once it printed its readiness line. :meth:`kill` (SIGKILL), :meth:`freeze` (SIGSTOP: a process that
    stops answering, as behind a cut network) and :meth:`thaw` (SIGCONT) make it go and come back."""

    def __init__(self, url: str, robot: str, subsystem: str, *args: str) -> None:
        self.url, self.robot, self.subsystem, self.args = url, robot, subsystem, args
        self.process: subprocess.Popen[str] | None = None
        self.output: list[str] = []

    def start(self) -> SkillWorker:
        command = [sys.executable, "-m", "tests.remote.skill_worker", "--wm", self.url, "--robot", self.robot]
        command += ["--subsystem", self.subsystem, *self.args]
        self.output = []
        self.process = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        ready = threading.Event()

        def read(process: subprocess.Popen[str]) -> None:
            assert process.stdout is not None
            for line in process.stdout:
                self.output.append(line.rstrip("\n"))
                if line.startswith("serving skills"):
                    ready.set()

        threading.Thread(target=read, args=(self.process,), daemon=True).start()
        deadline = time.monotonic() + START_TIMEOUT
        while not ready.wait(0.05):
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.kill()
                pytest.fail("the skill manager did not start:\n" + "\n".join(self.output))
        return self

    def kill(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.thaw()
            self.process.kill()
            self.process.wait(10)

    def freeze(self) -> None:
        assert self.process is not None
        self.process.send_signal(signal.SIGSTOP)

    def thaw(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGCONT)

    def stop(self) -> int | None:
        """SIGTERM (after a thaw), then SIGKILL after 10 s; the exit code."""
        if self.process is None:
            return None
        if self.process.poll() is None:
            self.thaw()
            self.process.terminate()
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(10)
        return self.process.returncode


@pytest.fixture
def skill_worker() -> Iterator[Callable[..., SkillWorker]]:
    """Start served skill managers (``skill_worker(url, robot, subsystem, *args)``); all stopped at teardown."""
    started: list[SkillWorker] = []

    def start(url: str, robot: str, subsystem: str, *args: str) -> SkillWorker:
        worker = SkillWorker(url, robot, subsystem, *args)
        started.append(worker)
        return worker.start()

    yield start
    for worker in started:
        worker.stop()


@contextmanager
def simulation_served_here(task: Path, wm_url: str, seed: int | None = None) -> Iterator[tuple[Any, str]]:
    """A task's simulation following the world served at ``wm_url``, served from this process (a thread),
    so a test can score from the simulator's ground truth; (the ServedSimulation, its zenoh:// address)."""
    from skiros.remote.sim_serve import open_simulation, serve_simulation

    sim = open_simulation(task, seed=seed, wm_url=wm_url, timeout=10.0)
    port, stop, ready = free_port(), threading.Event(), threading.Event()
    thread = threading.Thread(
        target=serve_simulation,
        args=(sim,),
        kwargs={"listen": [f"tcp/127.0.0.1:{port}"], "stop": stop, "ready": lambda _: ready.set(), "say": print},
        daemon=True,
    )
    thread.start()
    assert ready.wait(60.0), "the simulation did not start serving"
    try:
        yield sim, f"zenoh://127.0.0.1:{port}/{sim.world}"
    finally:
        stop.set()
        thread.join(30.0)
