"""Garbage sent to a world-model server: every request gets an error reply, the world stays as it was."""

from __future__ import annotations

import json
import os
import random
from collections.abc import Iterator

import pytest

from skiros.remote import ConflictError, RequestError, WorldClient
from skiros.remote.payloads import dumps, pack_triples
from skiros.world import namespaces as ns
from skiros.world.errors import CycleError, SanityCheckError, UnknownElementError
from skiros.world.store import QueryError
from tests.remote.conftest import ServerProcess

LAB = "http://skiros.dev/scenes/kitting_lab#"
IRI_PREDICATES = frozenset({ns.RDF_TYPE, ns.CONTAIN})


@pytest.fixture(scope="module")
def served() -> Iterator[ServerProcess]:
    server = ServerProcess(world="garbage").start()
    yield server
    server.stop()


@pytest.fixture
def client(served: ServerProcess) -> Iterator[WorldClient]:
    client = WorldClient(served.url, timeout=10.0)
    before = client.ask("version")
    yield client
    after = client.ask("version")  # still serving, and nothing of the garbage was applied
    assert (after["epoch"], after["version"]) == (before["epoch"], before["version"])
    client.close()


def tell(client: WorldClient, added=(), removed=(), *, epoch: str | None = None, base: int | None = None) -> dict:
    """Send a raw tell (no replica, so none of its checks), on the server's current version by default."""
    version = client.ask("version")
    request = {
        "epoch": version["epoch"] if epoch is None else epoch,
        "base": version["version"] if base is None else base,
        "added": pack_triples(added, IRI_PREDICATES),
        "removed": pack_triples(removed, IRI_PREDICATES),
    }
    return client.request(client.keys.tell, request, what="tell")


def test_random_bytes_to_every_key(client: WorldClient) -> None:
    rng = random.Random(0)
    keys = [client.keys.tell, client.keys.ask("element"), client.keys.snapshot, client.keys.log, client.keys.ontology]
    for key in keys:
        for size in (1, 17, 1000):
            garbage = bytes(rng.randrange(256) for _ in range(size))
            with pytest.raises(RequestError, match=r"not UTF-8|not JSON|JSON object|format"):
                client.request_bytes(key, garbage, what="garbage")


@pytest.mark.parametrize(
    ("payload", "reason"),
    [
        (b"[1, 2, 3]", "JSON object"),
        (b'"tell me"', "JSON object"),
        (b'{"epoch": "x"}', "format"),
        (b'{"format": "1"}', "format"),
        (b'{"format": 1}', "missing field"),
        (b'{"format": 1, "epoch": 5, "base": 1, "added": {}, "removed": {}}', "'epoch' must be str"),
        (b'{"format": 1, "epoch": "e", "base": "one", "added": {}, "removed": {}}', "'base' must be int"),
        (b'{"format": 1, "epoch": "e", "base": 1, "added": [], "removed": {}, "why": 1}', "unknown field"),
    ],
)
def test_wrong_json_to_the_tell(client: WorldClient, payload: bytes, reason: str) -> None:
    with pytest.raises(RequestError, match=reason):
        client.request_bytes(client.keys.tell, payload, what="tell")


def test_wrong_fields_in_asks(client: WorldClient) -> None:
    with pytest.raises(RequestError, match="'id' must be str"):
        client.ask("element", id=[1, 2])
    with pytest.raises(RequestError, match="unknown field"):
        client.ask("pose_of", id=":pallet", color="red")
    with pytest.raises(RequestError, match="direction"):
        client.ask("relations_of", id=":pallet", direction="sideways")
    with pytest.raises(RequestError, match="unknown class"):
        client.ask("instances_of", **{"class": "kit:Alternatr"})
    with pytest.raises(RequestError, match="unknown prefix"):
        client.ask("element", id="nope:pallet")


def test_unknown_keys_and_wildcards(client: WorldClient) -> None:
    with pytest.raises(RequestError, match=r"unknown ask 'colour'.*known: element"):
        client.ask("colour")
    replies = list(client.session.get(f"{client.keys.wm}/**", payload=dumps({}), timeout=5))
    assert replies and all(r.err is not None for r in replies)
    assert all("wildcard" in json.loads(r.err.payload.to_bytes())["error"]["message"] for r in replies)


def test_unknown_elements(client: WorldClient) -> None:
    with pytest.raises(UnknownElementError, match="':ghost'"):
        client.ask("element", id=":ghost")
    with pytest.raises(UnknownElementError):
        client.ask("pose_of", id=":pallet", frame=":ghost")
    with pytest.raises(RequestError, match="does not hold"):
        tell(client, removed=[(LAB + "ghost", ns.RDF_TYPE, ns.SKIROS + "Part")])
    with pytest.raises(SanityCheckError, match=r"\[reference\]"):
        tell(client, added=[(LAB + "pallet", ns.CONTAIN, LAB + "ghost")])


def test_tells_that_break_the_tree_are_rolled_back(client: WorldClient) -> None:
    pallet, alternator = LAB + "pallet", LAB + "alternator_1"
    parent = client.ask("element", id=pallet)["element"]["parent"]
    with pytest.raises(SanityCheckError, match=r"\[tree\].*exactly one parent, it has none"):
        tell(client, removed=[(parent, ns.CONTAIN, pallet)])
    with pytest.raises(CycleError):
        tell(client, removed=[(parent, ns.CONTAIN, pallet)], added=[(alternator, ns.CONTAIN, pallet)])
    with pytest.raises(SanityCheckError, match=r"\[pose\]"):
        tell(
            client,
            removed=[(pallet, ns.SKIROS + "orientationW", 1.0)],
            added=[(pallet, ns.SKIROS + "orientationW", 3.0)],
        )
    with pytest.raises(SanityCheckError, match="unknown property"):
        tell(client, added=[(pallet, ns.SKIROS + "colour", "red")])


def test_stale_and_future_versions(client: WorldClient) -> None:
    version = client.ask("version")
    with pytest.raises(ConflictError, match="another server epoch"):
        tell(client, epoch="not-this-one")
    with pytest.raises(RequestError, match="ahead of the server"):
        tell(client, base=version["version"] + 5)
    with pytest.raises(RequestError, match="'from' must be"):
        client.request(client.keys.log, {"epoch": version["epoch"], "from": version["version"] + 9}, what="log")


def test_sparql_updates_and_bad_queries(client: WorldClient) -> None:
    with pytest.raises(RequestError, match="updates are refused"):
        client.ask("sparql", query="PREFIX x: <urn:x#> DELETE WHERE { ?s ?p ?o }")
    with pytest.raises(RequestError, match="only SELECT and ASK"):
        client.ask("sparql", query="CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }")
    with pytest.raises(QueryError):
        client.ask("sparql", query="SELECT ?s WHERE { ?s ?p }")
    assert client.ask("sparql", query="ASK { :pallet a kit:Pallet }")["boolean"] is True


def test_an_oversized_request_is_refused_unread(client: WorldClient) -> None:
    huge = b'{"format": 1, "pad": "' + os.urandom(9 * 2**20).hex().encode() + b'"}'  # 18 MiB > 16 MiB
    with pytest.raises(RequestError, match="more than the limit"):
        client.request_bytes(client.keys.tell, huge, what="tell", timeout=30)
    with pytest.raises(RequestError, match="more than the"):
        client.request(client.keys.tell, {"pad": "x" * (17 * 2**20)}, what="tell")  # refused before sending
