"""OWL consistency with owlready2's HermiT reasoner (needs Java on the PATH).

The ontology and world are handed over as one N-Triples file without ``owl:imports``,
so owlready2 never tries to fetch an import over the network.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import pyoxigraph as ox

from skiros.world import namespaces as ns


@dataclass(frozen=True)
class ConsistencyResult:
    """``consistent`` is None when no check ran (``message`` says why)."""

    consistent: bool | None
    message: str


def java_available() -> bool:
    return shutil.which("java") is not None


def check_consistency(triples: Iterable[ox.Triple]) -> ConsistencyResult:
    """Run HermiT over ``triples``."""
    if not java_available():
        return ConsistencyResult(None, "Java is not installed, so OWL consistency (HermiT) was not checked")
    import owlready2

    kept = [t for t in triples if t.predicate.value != ns.OWL_IMPORTS]
    with tempfile.TemporaryDirectory(prefix="skiros-hermit-") as tmp:
        path = Path(tmp) / "world.nt"
        data = ox.serialize(kept, format=ox.RdfFormat.N_TRIPLES)
        assert data is not None  # without an output file, serialize returns the bytes
        path.write_bytes(data)
        world = owlready2.World()
        with path.open("rb") as handle:
            onto = world.get_ontology("urn:skiros:consistency-check").load(fileobj=handle, format="ntriples")
        try:
            with onto:
                owlready2.sync_reasoner_hermit(world, infer_property_values=False, debug=0)
            inconsistent = [str(c) for c in world.inconsistent_classes()]
        except owlready2.OwlReadyInconsistentOntologyError:
            return ConsistencyResult(False, "HermiT: the ontology and world are inconsistent")
        except Exception as exc:  # Java crashes, HermiT errors
            return ConsistencyResult(None, f"HermiT could not run: {exc}")
        finally:
            world.close()
    if inconsistent:
        return ConsistencyResult(False, f"HermiT: unsatisfiable classes {', '.join(inconsistent)}")
    return ConsistencyResult(True, "HermiT: consistent")
