"""``skiros skills serve`` and ``skiros run --remote-skills`` from the command line: bad input is a clear
error (exit code 2, no traceback) and nothing keeps running; a goal task runs on a served skill manager."""

from __future__ import annotations

from collections.abc import Callable

from tests.remote.conftest import REPO, ServerProcess, free_port


def test_bad_skill_manager_options_are_clear_errors(cli: Callable, server: ServerProcess) -> None:
    nobody = f"zenoh://127.0.0.1:{free_port()}/lab"
    cases = [
        (("--robot", ":robot", "--subsystem", "arm"), "say which world: --wm zenoh://HOST:PORT/WORLD"),
        (("--subsystem", "arm", "--wm", server.url), "a served skill manager belongs to a robot: give --robot"),
        (("--robot", ":nobody", "--wm", server.url), "--robot :nobody: no such element in the world 'lab'"),
        (("--robot", ":robot", "--wm", nobody), "cannot connect to the world 'lab'"),
        (
            ("--robot", ":robot", "--wm", server.url, "--sim", server.url),
            "no simulation answers for the simulation of world 'lab'",
        ),
        (("--robot", ":robot", "--wm", server.url, "--lease", "10"), "--lease must be at least 100 ms"),
        (("--robot", ":robot", "--wm", "http://x"), "a world address starts with zenoh://"),
    ]
    for args, expected in cases:
        code, out, err = cli("skills", "serve", *args)
        assert code == 2, (args, out, err)
        assert expected in err and "Traceback" not in err, (args, err)


def test_remote_skills_need_a_world_and_a_manager(cli: Callable, server: ServerProcess) -> None:
    code, _out, err = cli("run", REPO / "tasks" / "wm_goal.yaml", "--remote-skills")
    assert code == 2 and "--remote-skills needs --wm" in err
    code, _out, err = cli(
        "run", REPO / "tasks" / "wm_goal.yaml", "--wm", server.url, "--remote-skills", "--discover-timeout", "0.5"
    )
    assert code == 2 and "no skill manager of :robot announced itself on the world 'lab' within 0.5 s" in err


def test_a_goal_task_runs_on_a_served_skill_manager(cli: Callable, server: ServerProcess, skill_worker) -> None:
    skill_worker(server.url, ":robot", "arm")
    code, out, err = cli(
        "run", REPO / "tasks" / "wm_goal.yaml", "--wm", server.url, "--remote-skills", "--trace", "/dev/null"
    )
    assert code == 0, out + err
    assert "wall clock" in out and "✓ success: 4 skill runs succeeded" in out
