"""``skiros run --wm`` and ``skiros wm serve`` from the command line: tasks on a world in another process."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.remote.conftest import REPO, ServerProcess, free_port


def test_the_goal_task_plans_and_runs_on_a_remote_world(
    cli: Callable, server: ServerProcess, client_factory: Callable, tmp_path: Path
) -> None:
    trace = tmp_path / "goal.jsonl"
    code, out, err = cli("run", REPO / "tasks" / "wm_goal.yaml", "--wm", server.url, "--trace", trace)
    assert code == 0, out + err
    assert "✓ success" in out
    wm = client_factory(server.url)  # what the server holds now
    assert any(wm.is_a(e, "kit:Alternator") for e in wm.children_of(":compartment_a"))
    assert wm.iri(":compressor_1") in wm.children_of(":compartment_b")
    assert not any(wm.is_a(e, "skiros:Part") for e in wm.children_of(":gripper"))
    ends = [json.loads(line) for line in trace.read_text().splitlines() if '"skill_end"' in line]
    picked = ends[0]["changes"]["added"]  # the trace records the commits the replica got back
    assert [":gripper", "skiros:contain", ends[0]["params"]["object"]] in picked


def test_a_skill_sequence_runs_on_a_remote_world(
    cli: Callable, server: ServerProcess, client_factory: Callable
) -> None:
    wm = client_factory(server.url)
    parts = [e for e in wm.children_of(":pallet") if wm.is_a(e, "skiros:Part")]
    code, out, err = cli("run", REPO / "tasks" / "clear_pallet.yaml", "--wm", server.url, "--trace", "/dev/null")
    assert code == 0, out + err
    wm.sync()
    assert not any(wm.is_a(e, "skiros:Part") for e in wm.children_of(":pallet"))
    assert set(parts) <= set(wm.children_of(":compartment_b"))


def test_a_bad_world_address_is_bad_input(cli: Callable) -> None:
    code, _, err = cli("run", REPO / "tasks" / "wm_goal.yaml", "--wm", "http://localhost:7447/lab")
    assert code == 2 and "zenoh://HOST:PORT/WORLD" in err and "Traceback" not in err
    code, _, err = cli("run", REPO / "tasks" / "wm_goal.yaml", "--wm", f"zenoh://127.0.0.1:{free_port()}/lab")
    assert code == 2 and "cannot connect to the world 'lab'" in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--store", "oxigraph"), "needs --path"),
        (("--store", "disk"), "--store must be one of memory, oxigraph"),
        (("--path", "somewhere"), "the memory store has none"),
        (("--read-only", "reader"), "read-only users need --auth"),
        (("--auth", "no/such/users.txt"), "cannot read the user/password file"),
        (("--world", "a/b"), "world name 'a/b'"),
        (("--listen", "nonsense"), "--listen 'nonsense' is not a Zenoh endpoint"),
        (("--zenoh-config", "no/such.json5"), "not a Zenoh configuration file"),
    ],
)
def test_serve_refuses_bad_options(cli: Callable, args: tuple[str, ...], message: str) -> None:
    code, _, err = cli("wm", "serve", "kitting_lab.ttl", "--listen", f"tcp/127.0.0.1:{free_port()}", *args)
    assert code == 2 and message in err and "Traceback" not in err


def test_serve_refuses_a_bad_scene_and_a_port_in_use(cli: Callable, server: ServerProcess, tmp_path: Path) -> None:
    bad = tmp_path / "bad.ttl"
    bad.write_text("@prefix : <urn:x#> .\n:a :b\n")
    code, _, err = cli("wm", "serve", bad, "--listen", f"tcp/127.0.0.1:{free_port()}")
    assert code == 2 and "bad.ttl:" in err
    code, _, err = cli("wm", "serve", "kitting_lab.ttl", "--world", "other", "--listen", f"tcp/127.0.0.1:{server.port}")
    assert code == 2 and "Address already in use" in err


@pytest.mark.slow
def test_a_simulated_task_runs_on_a_remote_world(
    cli: Callable, server_factory: Callable, client_factory: Callable
) -> None:
    """The twin is built from the replica in the task's process; the world it changes is the server's."""
    server = server_factory("sim_cell.ttl", world="cell")
    code, out, err = cli("run", REPO / "tasks" / "sim_move_grasp.yaml", "--wm", server.url, "--trace", "/dev/null")
    assert code == 0, out + err
    wm = client_factory(server.url)
    assert wm.parent_of(":box") == wm.iri(":dock_table")
