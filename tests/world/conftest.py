"""A small AIMM world for the parent-rule and interface tests: a scene with a marked lander carrying two storages
(one holding a marked box with a grasp and its approach), a rover with an end effector and a
storage, and a second scene with a rock."""

from __future__ import annotations

import pytest

from skiros.world import Ontology, Pose, WorldModel
from skiros.world.interfaces import CallLog
from skiros.world.ontology import core_ontology_dir

NS = "http://skiros.dev/worlds/test#"


@pytest.fixture(scope="session")
def aimm_ontology() -> Ontology:
    return Ontology.load([core_ontology_dir() / "aimm.owl"])


@pytest.fixture
def log() -> CallLog:
    return CallLog()


@pytest.fixture
def site(aimm_ontology: Ontology) -> WorldModel:
    return build_site(aimm_ontology)


def build_site(aimm_ontology: Ontology) -> WorldModel:
    """The world of the module docstring (other test folders build it too)."""
    wm = WorldModel(aimm_ontology, namespace=NS)
    box3 = {"skiros:sizeX": 0.2, "skiros:sizeY": 0.2, "skiros:sizeZ": 0.2}
    with wm.transaction() as tx:
        tx.add_element("skiros:Scene", id=":lander_site", pose=Pose((10.0, 0.0, 0.0)))
        tx.add_element("aimm:Lander", id=":lander", parent=":lander_site", properties={"skiros:mass": 400.0})
        tx.add_element(
            "skiros:Shape",
            id=":lander_body",
            parent=":lander",
            pose=Pose((0.0, 0.0, 0.4)),
            properties={"skiros:sizeX": 1.5, "skiros:sizeY": 1.5, "skiros:sizeZ": 0.8},
        )
        tx.add_element(
            "skiros:FiducialMarker",
            id=":lander_tag",
            parent=":lander",
            pose=Pose((0.75, 0.0, 0.4)),
            properties={"aimm:markerId": 7, "aimm:markerFamily": "DICT_APRILTAG_36h11", "aimm:markerSize": 0.2},
        )
        for k in range(2):
            tx.add_element(
                "skiros:Storage",
                id=f":slot_{k}",
                parent=":lander",
                pose=Pose((0.5 * k, 0.0, 0.8)),
                properties={"skiros:occupied": k == 0},
            )
            tx.add_element(
                "skiros:ManipulatorApproach", id=f":slot_{k}_approach", parent=f":slot_{k}", pose=Pose((0.0, 0.0, 0.2))
            )
        tx.add_element(
            "aimm:PayloadBox",
            id=":box",
            parent=":slot_0",
            pose=Pose((0.0, 0.0, 0.1)),
            properties={"skiros:mass": 2.0, **box3},
        )
        tx.add_element(
            "skiros:FiducialMarker",
            id=":box_tag",
            parent=":box",
            pose=Pose((0.1, 0.0, 0.0)),
            properties={"aimm:markerId": 3, "aimm:markerFamily": "DICT_APRILTAG_36h11", "aimm:markerSize": 0.08},
        )
        tx.add_element(
            "skiros:Grasp",
            id=":box_grasp",
            parent=":box",
            pose=Pose((0.0, 0.0, 0.1)),
            properties={"skiros:gripperWidth": 0.08, "skiros:graspForce": 40.0},
        )
        tx.add_element(
            "skiros:ManipulatorApproach", id=":box_grasp_approach", parent=":box_grasp", pose=Pose((0.0, 0.0, 0.1))
        )
        tx.add_element(
            "aimm:RobotBase",
            id=":rover",
            parent=":lander_site",
            pose=Pose((2.0, 0.0, 0.0)),
            properties={"skiros:mass": 100.0},
        )
        tx.add_element(
            "aimm:EndEffector",
            id=":effector",
            parent=":rover",
            pose=Pose((0.5, 0.0, 1.0)),
            properties={"skiros:mass": 1.0},
        )
        tx.add_element(
            "skiros:Storage",
            id=":rover_slot",
            parent=":rover",
            pose=Pose((-0.2, 0.0, 0.5)),
            properties={"skiros:occupied": False},
        )
        tx.add_element("skiros:Scene", id=":far_site", pose=Pose((50.0, 0.0, 0.0)))
        tx.add_element(
            "aimm:Rock",
            id=":rock",
            parent=":far_site",
            pose=Pose((1.0, 0.0, 0.1)),
            properties={"skiros:mass": 50.0, **box3},
        )
    return wm
