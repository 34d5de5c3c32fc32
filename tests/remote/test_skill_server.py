"""A served skill manager (in this process, on a world served by another) against bad input: every bad
request gets an error reply naming what is wrong and the server keeps serving; a manager whose
description of a skill differs from the task manager's ontology is refused, naming the skill."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from skills.common import ONTOLOGY as COMMON
from skills.common.basic import Wait
from skills.common.wm_pick_place import WmPick, WmPlace
from skiros.remote import RemoteWorldModel, RequestError, SkillManagerError, WorldAddress, WorldClient
from skiros.remote.keys import SkillManagerKeys
from skiros.remote.session import client_config, open_session
from skiros.remote.skill_discovery import SkillManagerDiscovery
from skiros.remote.skill_server import SkillServer
from skiros.skill import SkillManager, WallClock
from skiros.world import WorldModel
from tests.remote.conftest import ServerProcess

SCENE = Path(__file__).resolve().parents[2] / "ontology" / "scenes" / "kitting_lab.ttl"


@pytest.fixture
def serve_manager(server: ServerProcess) -> Iterator[Callable[..., SkillServer]]:
    """``serve_manager(wm, subsystem, skills=...)``: a manager of ``:robot`` on ``wm`` with the common skills, served on a
    session of its own connected to ``server``; closed at teardown."""
    started: list[SkillServer] = []

    def start(
        wm: WorldModel,
        subsystem: str,
        skills: tuple[type, ...] = (Wait, WmPick, WmPlace),
        offer: tuple[str, ...] | None = None,
    ) -> SkillServer:
        manager = SkillManager(wm, subsystem, robot=":robot", clock=WallClock())
        manager.load(list(skills))
        session = open_session(client_config(WorldAddress.parse(server.url)), "the test's skill server")
        skill_server = SkillServer(manager, session, server.world, offer=offer)
        skill_server.start()
        started.append(skill_server)
        return skill_server

    yield start
    for skill_server in started:
        skill_server.close()
        skill_server.session.close()


@pytest.fixture
def requests(server: ServerProcess) -> Iterator[WorldClient]:
    client = WorldClient(server.url, timeout=2.0)
    yield client
    client.close()


def test_bad_requests_get_error_replies_and_the_manager_keeps_serving(
    server: ServerProcess, client_factory, serve_manager, requests: WorldClient
) -> None:
    keys: SkillManagerKeys = serve_manager(client_factory(server.url), "arm").keys
    wait = "http://skiros.dev/ontology/skills/common.owl#Wait"
    bad: list[tuple[str, dict | bytes, str]] = [
        (keys.start, b"\xff\xfe not json", "not UTF-8"),
        (keys.start, b"[1, 2]", "must be a JSON object"),
        (keys.start, {"skill": wait, "params": {}}, "missing field 'call'"),
        (keys.start, {"call": "c1", "skill": wait, "params": {}, "speed": 3}, r"unknown field\(s\) speed"),
        (keys.start, {"call": "c1", "skill": "common:Fly", "params": {}}, "offers no skill common:Fly"),
        (keys.start, {"call": "c1", "skill": wait, "params": {"duration": "soon"}}, "parameter 'duration'"),
        (keys.start, {"call": "c1", "skill": wait, "params": {"speed": 1}}, "has no parameter 'speed'"),
        (
            keys.start,
            {"call": "c2", "skill": wait, "params": {"duration": 0.1}, "sent": time.time() - 60, "timeout": 2},
            "its caller gave up",
        ),
        (keys.control, {"call": "nobody", "action": "pause"}, "no call 'nobody'"),
        (keys.control, {"call": "c1", "action": "explode"}, "unknown action 'explode'"),
        (keys.describe, {"robot": 1}, r"unknown field\(s\) robot"),
    ]
    for key, payload, expected in bad:
        with pytest.raises(RequestError, match=expected):
            if isinstance(payload, bytes):
                requests.request_bytes(key, payload, what=key)
            else:
                requests.request(key, payload, what=key)
    reply = requests.request(keys.start, {"call": "ok-1", "skill": wait, "params": {"duration": 0.05}}, what="start")
    assert reply["call"] == "ok-1" and reply["started"] is True  # grounded and ticked once before the reply
    with pytest.raises(RequestError, match="was started already"):
        requests.request(keys.start, {"call": "ok-1", "skill": wait, "params": {"duration": 0.05}}, what="start")
    described = requests.request(keys.describe, {}, what="describe")
    assert described["subsystem"] == "arm" and {s["iri"] for s in described["skills"]} >= {wait}


def test_a_manager_whose_description_of_a_skill_differs_is_refused_naming_it(
    server: ServerProcess, client_factory, serve_manager, tmp_path: Path
) -> None:
    changed = tmp_path / "common.owl"  # the pick's part no longer reserved: another contract
    changed.write_text(
        COMMON.read_text(encoding="utf-8").replace("skiros:parameterReserved true", ""), encoding="utf-8"
    )
    serve_manager(WorldModel.from_scene(str(SCENE), ontologies=[str(changed)]), "odd")
    wm: RemoteWorldModel = client_factory(server.url)
    discovery = SkillManagerDiscovery(wm, ":robot")
    try:
        with pytest.raises(SkillManagerError, match=r"robot/odd offers common:WmPick with a description that differs"):
            discovery.wait(10)
    finally:
        discovery.close()


class SlowFirstTick(Wait):
    """A wait whose first tick takes 1.5 s (as a first camera capture on served devices may)."""

    def on_start(self) -> None:
        time.sleep(1.5)
        super().on_start()


def test_a_start_whose_first_tick_is_slow_is_answered_within_its_callers_timeout(
    server: ServerProcess, client_factory, serve_manager
) -> None:
    keys: SkillManagerKeys = serve_manager(client_factory(server.url), "slow", (SlowFirstTick,)).keys
    wait = "http://skiros.dev/ontology/skills/common.owl#Wait"
    client = WorldClient(server.url, timeout=1.0)  # shorter than the first tick
    try:
        start = {"call": "slow-1", "skill": wait, "params": {"duration": 0.05}, "sent": time.time(), "timeout": 1.0}
        reply = client.request(keys.start, start, what="start")  # answered, not timed out
        assert reply["call"] == "slow-1" and reply["status"] == "running"
    finally:
        client.close()


def test_a_manager_offers_only_the_skills_it_is_told_to_and_refuses_the_others(
    server: ServerProcess, client_factory, serve_manager, requests: WorldClient
) -> None:
    wait = "http://skiros.dev/ontology/skills/common.owl#Wait"
    pick = "http://skiros.dev/ontology/skills/common.owl#WmPick"
    keys: SkillManagerKeys = serve_manager(client_factory(server.url), "base", offer=(wait,)).keys
    described = requests.request(keys.describe, {}, what="describe")
    assert [s["iri"] for s in described["skills"]] == [wait]
    with pytest.raises(RequestError, match=r"offers no skill .*WmPick \(it offers: common:Wait\)"):
        requests.request(keys.start, {"call": "p-1", "skill": pick, "params": {}}, what="start")
    wm: RemoteWorldModel = client_factory(server.url)
    discovery = SkillManagerDiscovery(wm, ":robot")
    try:
        (base,) = discovery.wait(10)
        assert [e.description.iri for e in base.skills()] == [wait]  # a task manager plans with that one only
    finally:
        discovery.close()


def test_offering_a_skill_the_manager_does_not_have_is_a_clear_error(server: ServerProcess) -> None:
    from skiros.remote.errors import ConfigurationError
    from skiros.remote.skills_serve import open_served_manager

    with pytest.raises(ConfigurationError, match=r"--offer common:Fly: the skill manager 'arm' has no such skill"):
        open_served_manager(":robot", "arm", wm_url=server.url, offer=["common:Wait", "common:Fly"])


def test_a_task_run_against_a_manager_whose_description_differs_exits_2_naming_skill_and_manager(
    server: ServerProcess, serve_manager, cli, tmp_path: Path
) -> None:
    changed = tmp_path / "common.owl"  # the pick's part no longer reserved: another contract
    changed.write_text(
        COMMON.read_text(encoding="utf-8").replace("skiros:parameterReserved true", ""), encoding="utf-8"
    )
    serve_manager(WorldModel.from_scene(str(SCENE), ontologies=[str(changed)]), "odd")
    trace = tmp_path / "run.jsonl"
    task = Path(__file__).resolve().parents[2] / "tasks" / "wm_goal.yaml"
    code, out, err = cli("run", task, "--wm", server.url, "--remote-skills", "--trace", trace)
    assert code == 2, out + err
    assert "robot/odd offers common:WmPick with a description that differs" in err and "Traceback" not in err
    assert not trace.exists()  # nothing ran
