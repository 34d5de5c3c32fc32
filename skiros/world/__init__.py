"""The world model: OWL ontology, world instance, spatial tree, hypotheses, transactions.

The front door is :class:`WorldModel`; :class:`Pose` is the transform type used everywhere.
"""

from skiros.world.changes import ChangeSet, Subscription
from skiros.world.element import Element, Relation
from skiros.world.errors import (
    CycleError,
    ParseError,
    SanityCheckError,
    UnknownElementError,
    UnknownNameError,
    WorldModelError,
)
from skiros.world.ontology import Ontology, OntologyCatalog
from skiros.world.pose import Pose, PoseError
from skiros.world.reasoner import Reasoner
from skiros.world.store import OxigraphStore, QueryError, RdflibStore, TripleStore
from skiros.world.transaction import (
    AddElement,
    Change,
    Relate,
    RemoveElement,
    Reparent,
    SetPose,
    SetProperty,
    Transaction,
    Unrelate,
)
from skiros.world.world_model import WorldModel

__all__ = [
    "AddElement",
    "Change",
    "ChangeSet",
    "CycleError",
    "Element",
    "Ontology",
    "OntologyCatalog",
    "OxigraphStore",
    "ParseError",
    "Pose",
    "PoseError",
    "QueryError",
    "RdflibStore",
    "Reasoner",
    "Relate",
    "Relation",
    "RemoveElement",
    "Reparent",
    "SanityCheckError",
    "SetPose",
    "SetProperty",
    "Subscription",
    "Transaction",
    "TripleStore",
    "UnknownElementError",
    "UnknownNameError",
    "Unrelate",
    "WorldModel",
    "WorldModelError",
]
