"""AIMM-WM's five tell/ask interfaces (seed 003 §IV) over one world model.

Each interface is a small facade of :class:`~skiros.world.WorldModel` for one kind of
component — :class:`~skiros.world.interfaces.GenericInterface` (nodes, edges, pair/triplet queries), :class:`~skiros.world.interfaces.FileInterface`
(YAML state in and out), :class:`~skiros.world.interfaces.PhysicalInterface` (collision worlds, mass properties),
:class:`~skiros.world.interfaces.PerceptionInterface` (marker and feature geometry, detected poses told back) and
:class:`~skiros.world.interfaces.DecisionInterface` (lists of objects and conditions, expected results). Every call is
logged with its caller in a :class:`~skiros.world.interfaces.CallLog` when one is given. The node types and their
parent rules are in ``ontology/aimm.owl``; ``skiros.remote.interface_services`` serves the
interfaces over Zenoh.
"""

from skiros.world.interfaces.calls import INTERFACES, Call, CallLog, Interface
from skiros.world.interfaces.decision import DecisionInterface
from skiros.world.interfaces.file import FileInterface, dump_yaml, load_yaml
from skiros.world.interfaces.generic import GenericInterface
from skiros.world.interfaces.perception import MarkerGeometry, PerceptionInterface
from skiros.world.interfaces.physical import CollisionObject, MassProperties, PhysicalInterface

__all__ = [
    "INTERFACES",
    "Call",
    "CallLog",
    "CollisionObject",
    "DecisionInterface",
    "FileInterface",
    "GenericInterface",
    "Interface",
    "MarkerGeometry",
    "MassProperties",
    "PerceptionInterface",
    "PhysicalInterface",
    "dump_yaml",
    "load_yaml",
]
