"""Exposure (issue 16 item 6): YAML is read safely, no text is evaluated as Python, SPARQL
updates are refused from anything remote, and every network listener is on loopback unless
configured otherwise — checked in the source (with ``ast``) and by starting each server and
reading the addresses its process binds."""

from __future__ import annotations

import ast
import importlib
import inspect
import socket
from collections.abc import Callable, Iterator
from pathlib import Path

import psutil
import pytest

from skiros.core.errors import SkirosError
from skiros.remote.asks import ask_sparql
from skiros.remote.keys import SimKeys, WorldKeys
from skiros.remote.serve import is_loopback
from skiros.remote.session import DEFAULT_LISTEN, base_config, client_config, open_session, server_config
from skiros.remote.sim_serve import DEFAULT_SIM_LISTEN
from skiros.task.task_file import load_task
from skiros.task.yaml_document import TaskFileError
from skiros.world import WorldModel
from tests.conftest import KITTING_LAB

REPO = Path(__file__).resolve().parents[1]
#: the code that runs (the tests may do what they like)
SOURCES = ("skiros", "skills", "primitives", "devices", "benchmarks", "tools", "examples")

#: calls that build arbitrary Python objects from YAML, or run text as code
UNSAFE_YAML = {"load", "load_all", "unsafe_load", "unsafe_load_all", "full_load", "full_load_all"}
UNSAFE_LOADERS = {"Loader", "UnsafeLoader", "FullLoader", "CLoader", "CUnsafeLoader", "CFullLoader"}
CODE_FROM_TEXT = {"eval", "exec", "__import__"}
UNSAFE_MODULES = {"pickle", "cPickle", "marshal", "shelve", "dill"}


def python_files() -> Iterator[Path]:
    for top in SOURCES:
        yield from sorted((REPO / top).rglob("*.py"))


def unsafe_uses(source: str, where: str) -> list[str]:
    """``where:line: what`` for each unsafe YAML load, eval/exec, or unpickling module in ``source``."""
    tree = ast.parse(source, where)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "yaml":
            if node.attr in UNSAFE_YAML or node.attr in UNSAFE_LOADERS:
                found.append(f"{where}:{node.lineno}: yaml.{node.attr}")
        elif isinstance(node, ast.ImportFrom) and node.module == "yaml":
            for alias in node.names:
                if alias.name in UNSAFE_YAML or alias.name in UNSAFE_LOADERS:
                    found.append(f"{where}:{node.lineno}: from yaml import {alias.name}")
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in CODE_FROM_TEXT:
            found.append(f"{where}:{node.lineno}: {node.func.id}(…)")
        elif isinstance(node, ast.Import | ast.ImportFrom):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            found += [f"{where}:{node.lineno}: import {n}" for n in names if n.split(".")[0] in UNSAFE_MODULES]
    return found


def test_the_scan_finds_what_it_looks_for() -> None:
    source = (
        "import yaml, pickle\nfrom yaml import FullLoader\nyaml.load(t, Loader=yaml.Loader)\neval('1')\nexec('x')\n"
    )
    found = unsafe_uses(source, "probe.py")
    assert sorted(f.split(": ", 1)[1] for f in found) == sorted(
        ["import pickle", "from yaml import FullLoader", "yaml.load", "yaml.Loader", "eval(…)", "exec(…)"]
    )


def test_no_unsafe_yaml_no_eval_no_unpickling_in_the_source() -> None:
    files = list(python_files())
    assert len(files) > 100  # the scan saw the code
    found = [
        use for path in files for use in unsafe_uses(path.read_text(encoding="utf-8"), str(path.relative_to(REPO)))
    ]
    assert found == []


def test_a_yaml_tag_that_would_build_a_python_object_is_bad_input(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    task = tmp_path / "evil.yaml"
    task.write_text(
        "task: evil\n"
        "scene: kitting_lab.ttl\n"
        f'note: !!python/object/apply:os.system ["touch {marker}"]\n'
        "sequence:\n  - skill: common:Wait\n    params: {duration: 0.1}\n"
    )
    with pytest.raises(TaskFileError) as caught:
        load_task(task)
    assert caught.value.line == 3 and "python/object/apply" in str(caught.value)
    assert not marker.exists()


def test_goal_and_condition_text_is_read_not_run(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    task = tmp_path / "goal.yaml"
    code = f"__import__('os').system('touch {marker}')"
    task.write_text(f'task: goal\nscene: kitting_lab.ttl\ngoal:\n  - "{code}"\n')
    with pytest.raises(TaskFileError) as caught:
        load_task(task)
    assert caught.value.line is not None
    assert not marker.exists()


# -- SPARQL from remote ----------------------------------------------------------------------
UPDATES = [
    "INSERT DATA { <urn:a> <urn:b> <urn:c> }",
    "delete where { ?s ?p ?o }",
    "PREFIX x: <urn:x#>\n# a comment\nINSERT { x:a x:b x:c } WHERE {}",
    "BASE <urn:x>  DELETE DATA { <a> <b> <c> }",
    "# SELECT in a comment\nCLEAR ALL",
    "DROP GRAPH <urn:g>",
    "LOAD <http://example.com/x.ttl>",
    "CREATE GRAPH <urn:g>",
    "ADD DEFAULT TO <urn:g>",
    "MOVE DEFAULT TO <urn:g>",
    "COPY DEFAULT TO <urn:g>",
    "WITH <urn:g> DELETE { ?s ?p ?o } WHERE { ?s ?p ?o }",
    "SELECT * WHERE { ?s ?p ?o } ; INSERT DATA { <urn:a> <urn:b> <urn:c> }",
    "ASK {} DELETE WHERE { ?s ?p ?o }",
    "CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }",
    "",
]


@pytest.fixture(scope="module")
def lab() -> WorldModel:
    return WorldModel.from_scene(str(KITTING_LAB))


@pytest.mark.parametrize("query", UPDATES)
def test_a_remote_sparql_ask_changes_nothing(lab: WorldModel, query: str) -> None:
    before = (lab.revision, sorted(lab.sparql("SELECT ?s ?p ?o WHERE { ?s ?p ?o }"), key=repr))
    with pytest.raises(SkirosError):  # RequestError, or QueryError for what does not parse: an error reply
        ask_sparql(lab, {"query": query})
    assert (lab.revision, sorted(lab.sparql("SELECT ?s ?p ?o WHERE { ?s ?p ?o }"), key=repr)) == before


def test_a_remote_sparql_select_is_answered(lab: WorldModel) -> None:
    reply = ask_sparql(lab, {"query": "# rows\nselect ?s WHERE { ?s ?p ?o } LIMIT 3"})
    assert len(reply["rows"]) == 3


# -- listeners -------------------------------------------------------------------------------
def bound_addresses() -> set[tuple[str, str, int]]:
    """(kind, address, port) of every socket this process listens on or has bound without a peer."""
    found = set()
    for c in psutil.Process().net_connections(kind="inet"):
        if c.laddr and (c.status == psutil.CONN_LISTEN or (c.type == socket.SOCK_DGRAM and not c.raddr)):
            kind = "udp" if c.type == socket.SOCK_DGRAM else "tcp"
            found.add((kind, c.laddr.ip, c.laddr.port))
    return found


def opened_by(start: Callable[[], Callable[[], None]]) -> set[tuple[str, str, int]]:
    """The addresses bound while ``start`` ran (it returns what stops it, called afterwards)."""
    before = bound_addresses()
    stop = start()
    try:
        return bound_addresses() - before
    finally:
        stop()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_the_defaults_listen_on_loopback() -> None:
    from skiros.monitor.server import MonitorServer

    monitor_cli = importlib.import_module("skiros.cli.monitor")  # skiros.cli.monitor is also a command's name

    assert is_loopback(DEFAULT_LISTEN) and is_loopback(DEFAULT_SIM_LISTEN)
    assert inspect.signature(MonitorServer).parameters["host"].default == "127.0.0.1"
    assert monitor_cli.LOOPBACK == "127.0.0.1"
    for keys in (WorldKeys("lab"), SimKeys("lab")):
        assert server_config(keys).get_json("listen/endpoints") in (f'["{DEFAULT_LISTEN}"]', f"['{DEFAULT_LISTEN}']")
    for config in (server_config(WorldKeys("lab")), base_config("client")):
        assert config.get_json("scouting/multicast/enabled") == "false"
        assert config.get_json("scouting/gossip/enabled") == "false"


@pytest.mark.parametrize("keys", [WorldKeys("lab"), SimKeys("lab")], ids=["world server", "device server"])
def test_a_server_session_binds_loopback_only(keys: WorldKeys | SimKeys) -> None:
    port = free_port()

    def start() -> Callable[[], None]:
        session = open_session(server_config(keys, listen=[f"tcp/127.0.0.1:{port}"]), "the test server")
        return session.close

    opened = opened_by(start)
    assert ("tcp", "127.0.0.1", port) in opened
    assert {address for _, address, _ in opened} == {"127.0.0.1"}, opened


def test_a_client_session_listens_nowhere() -> None:
    """Replicas, device proxies, served skill managers and run announcers open client sessions (client_config)."""
    from skiros.remote.keys import WorldAddress

    port = free_port()
    server = open_session(server_config(WorldKeys("lab"), listen=[f"tcp/127.0.0.1:{port}"]), "the test server")
    try:

        def start() -> Callable[[], None]:
            client = open_session(client_config(WorldAddress.parse(f"zenoh://127.0.0.1:{port}/lab")), "the server")
            return client.close

        opened = opened_by(start)
    finally:
        server.close()
    assert {(kind, address) for kind, address, _ in opened if kind == "tcp"} == set(), opened
    assert all(address == "127.0.0.1" for _, address, _ in opened), opened


def test_the_monitor_server_binds_loopback_only() -> None:
    from skiros.monitor.control import Controller
    from skiros.monitor.hub import MonitorHub
    from skiros.monitor.images import ImageStore
    from skiros.monitor.server import MonitorServer

    def start() -> Callable[[], None]:
        server = MonitorServer(Controller(MonitorHub(), ImageStore()), port=0)  # the default host
        server.start()
        return server.stop

    opened = opened_by(start)
    assert opened and {address for _, address, _ in opened} == {"127.0.0.1"}, opened
