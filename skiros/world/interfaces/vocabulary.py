"""The names of AIMM-WM's node types and properties (``ontology/aimm.owl`` and the core)."""

from __future__ import annotations

from skiros.world.namespaces import SKIROS

AIMM = "http://skiros.dev/ontology/aimm.owl#"
#: the ontology IRI a world imports to get the node types and their parent rules
AIMM_ONTOLOGY = "http://skiros.dev/ontology/aimm.owl"

PHYSICAL_OBJECT = SKIROS + "PhysicalObject"
PHYSICAL_BODY = AIMM + "PhysicalBody"
ROBOT = SKIROS + "Robot"
ROBOT_BASE = AIMM + "RobotBase"
END_EFFECTOR = AIMM + "EndEffector"
SHAPE = SKIROS + "Shape"
FIDUCIAL_MARKER = SKIROS + "FiducialMarker"
GRASP = SKIROS + "Grasp"
STORAGE = SKIROS + "Storage"
APPROACH = SKIROS + "ManipulatorApproach"
NAVIGATION_LOCATION = SKIROS + "NavigationLocation"
DEPENDENCY_GROUP = AIMM + "DependencyGroup"

MASS = SKIROS + "mass"
SHAPE_TYPE = SKIROS + "shapeType"
MESH_URI = SKIROS + "meshUri"
VOXEL_URI = AIMM + "voxelUri"
OCCUPIED = SKIROS + "occupied"
MARKER_ID = AIMM + "markerId"
MARKER_FAMILY = AIMM + "markerFamily"
MARKER_SIZE = AIMM + "markerSize"
