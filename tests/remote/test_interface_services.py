"""The five interfaces served over Zenoh: each client gives what the Python API gives, tells are
checked and rolled back on the server, bad requests get errors naming what is wrong, and the
server's log records every call with its caller."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from skiros.remote.errors import RequestError
from skiros.remote.in_process import served_in_process
from skiros.remote.interface_services import CLIENTS, InterfaceServices, fetch_calls
from skiros.world import Ontology, Pose, SanityCheckError, WorldModel
from skiros.world.interfaces import DecisionInterface, GenericInterface, PerceptionInterface, PhysicalInterface
from skiros.world.ontology import core_ontology_dir
from tests.world.conftest import build_site


@pytest.fixture
def site() -> WorldModel:
    return build_site(Ontology.load([core_ontology_dir() / "aimm.owl"]))


@pytest.fixture
def interface_server(site: WorldModel) -> Iterator[tuple[str, InterfaceServices]]:
    services = InterfaceServices()
    with served_in_process(site, "aimm_test", services=[services]) as (_server, url):
        yield url, services


def test_each_client_answers_as_the_python_api(
    site: WorldModel, interface_server: tuple[str, InterfaceServices]
) -> None:
    url, _ = interface_server
    clients = {name: cls(url, f"{name}_user") for name, cls in CLIENTS.items()}
    try:
        g, f, p, v, d = (clients[n] for n in ("generic", "file", "physical", "perception", "decision"))
        assert g.pairs("skiros:Storage", "aimm:PayloadBox") == GenericInterface(site).pairs(
            "skiros:Storage", "aimm:PayloadBox"
        )
        assert g.pose(":box", ":rover") == site.pose_of(":box", ":rover")
        assert p.collision_world(scene=":lander_site", frame=":rover") == PhysicalInterface(site).collision_world(
            scene=":lander_site", frame=":rover"
        )
        assert p.mass_properties(":lander") == PhysicalInterface(site).mass_properties(":lander")
        assert v.marker_geometry(":box") == PerceptionInterface(site).marker_geometry(":box")
        assert d.marked_storages(empty=False) == DecisionInterface(site).marked_storages(empty=False)
        assert "aimm:PayloadBox" in f.dump_text()
        d.expect_placed(":box", ":rover_slot")
        assert site.parent_of(":box") == site.iri(":rover_slot")
        tag_x = site.pose_of(":box_tag").position[0]
        g.set_pose(":rover", Pose((3.0, 0.0, 0.0)))  # 1 m on: the box on the rover moves with it
        assert site.pose_of(":box_tag").position[0] == pytest.approx(tag_x + 1.0)
    finally:
        for client in clients.values():
            client.close()


def test_refused_and_bad_requests_say_why_and_change_nothing(
    site: WorldModel, interface_server: tuple[str, InterfaceServices]
) -> None:
    url, services = interface_server
    g = CLIENTS["generic"](url, "fuzzer")
    try:
        before = sorted(site._index.triples())
        with pytest.raises(SanityCheckError, match="parent rule of skiros:Grasp"):
            g.reparent(":box_grasp", ":slot_1")
        with pytest.raises(SanityCheckError, match="non-finite"):
            g.call("set_pose", node=":box", pose={"position": [float("nan"), 0.0, 0.0]})
        with pytest.raises(RequestError, match="takes no argument colour"):
            g.call("set_pose", node=":box", pose={"position": [0, 0, 0]}, colour="red")
        with pytest.raises(RequestError, match="needs node"):
            g.call("get_node")
        with pytest.raises(RequestError, match="not a pose"):
            g.call("set_pose", node=":box", pose={"position": [0, 0]})
        assert sorted(site._index.triples()) == before
        assert len(services.log) == 0
    finally:
        g.close()


def test_the_servers_log_names_each_caller(site: WorldModel, interface_server: tuple[str, InterfaceServices]) -> None:
    url, _ = interface_server
    nav, planner = CLIENTS["generic"](url, "navigation"), CLIENTS["physical"](url, "motion_planner")
    try:
        nav.set_pose(":rover", Pose((2.5, 0.0, 0.0)))
        planner.collision_world(scene=":lander_site")
        log = fetch_calls(nav.client)
        assert [(c.caller, c.interface, c.operation, c.kind) for c in log] == [
            ("navigation", "generic", "set_pose", "tell"),
            ("motion_planner", "physical", "collision_world", "ask"),
        ]
    finally:
        nav.close()
        planner.close()


COMPONENT = """
import sys
from skiros.remote.interface_services import GenericClient, PhysicalClient
from skiros.world import Pose

url = sys.argv[1]
navigation = GenericClient(url, "navigation")
navigation.set_pose(":rover", Pose((4.0, 0.0, 0.0)))
planner = PhysicalClient(url, "motion_planner")
print(len(planner.collision_world(scene=":lander_site", exclude=[":rover"])))
navigation.close()
planner.close()
"""


def test_components_in_their_own_processes(
    site: WorldModel, interface_server: tuple[str, InterfaceServices], tmp_path
) -> None:
    import subprocess
    import sys

    url, services = interface_server
    script = tmp_path / "component.py"
    script.write_text(COMPONENT)
    done = subprocess.run([sys.executable, str(script), url], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "2"  # the lander's shape and the box
    assert site.pose_of(":rover").position == pytest.approx((14.0, 0.0, 0.0))
    assert [(c.caller, c.operation) for c in services.log] == [
        ("navigation", "set_pose"),
        ("motion_planner", "collision_world"),
    ]


def test_skiros_wm_serve_serves_the_interfaces(server_factory) -> None:
    server = server_factory("sim_cell.ttl", world="cell", args=("--interfaces",))
    client = CLIENTS["generic"](server.url, "tester")
    try:
        assert client.children(":world")
        with pytest.raises(SanityCheckError):
            client.reparent(":world", ":world")
    finally:
        client.close()
