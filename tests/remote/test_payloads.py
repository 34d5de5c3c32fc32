"""Addresses, key space, payload formats and error replies: no network needed."""

from __future__ import annotations

import json

import pytest

from skiros.remote.asks import query_form
from skiros.remote.errors import ConflictError, RequestError
from skiros.remote.keys import WorldAddress, WorldKeys
from skiros.remote.payloads import (
    FORMAT,
    Commit,
    decode_commit,
    dumps,
    encode_commit,
    error_payload,
    fields,
    loads,
    pack_triples,
    raise_error,
    unpack_triples,
)
from skiros.remote.session import access_rules, client_config, read_users, server_config
from skiros.world.errors import CycleError, SanityCheckError, UnknownElementError

TYPE = "http://www.w3.org/1999/02/22-rdf-syntax-ns#type"
CONTAIN = "http://skiros.dev/ontology/skiros.owl#contain"
X = "http://skiros.dev/ontology/skiros.owl#positionX"
IRI_PREDICATES = frozenset({TYPE, CONTAIN})


def test_addresses_parse_and_name_what_is_wrong() -> None:
    address = WorldAddress.parse("zenoh://robot:secret@10.0.0.2:7448/lab")
    assert (address.host, address.port, address.world, address.user, address.password) == (
        "10.0.0.2",
        7448,
        "lab",
        "robot",
        "secret",
    )
    assert address.endpoint == "tcp/10.0.0.2:7448"
    assert str(address) == "zenoh://robot@10.0.0.2:7448/lab"  # the password is not printed
    assert WorldAddress.parse("zenoh://localhost/lab").port == 7447
    assert WorldAddress.parse("zenoh+tls://robot.local:7448/lab").endpoint == "tls/robot.local:7448"
    for url, reason in [
        ("http://localhost:7447/lab", "zenoh://"),
        ("zenoh://localhost:7447", "no world name"),
        ("zenoh://localhost:99999/lab", "port"),
        ("zenoh://localhost:7447/a/b", "world name"),
        ("zenoh://localhost:7447/l*b", "world name"),
    ]:
        with pytest.raises(RequestError, match=reason):
            WorldAddress.parse(url)


def test_the_key_space_of_a_world() -> None:
    keys = WorldKeys("lab")
    assert keys.tell == "skiros/lab/wm/tell"
    assert keys.ask("pose_of") == "skiros/lab/wm/ask/pose_of"
    assert keys.changes == "skiros/lab/wm/changes"
    assert keys.alive == "skiros/lab/alive/wm"
    with pytest.raises(RequestError):
        WorldKeys("no/slashes")


def test_packed_triples_keep_iris_once_and_literal_types_apart() -> None:
    triples = [
        ("urn:a", TYPE, "urn:Part"),
        ("urn:a", X, 1.0),
        ("urn:b", X, 1),
        ("urn:b", X, True),
        ("urn:a", CONTAIN, "urn:b"),
        ("urn:b", "urn:label", "urn:a"),  # a string literal that looks like an IRI stays a literal
    ]
    packed = pack_triples(triples, IRI_PREDICATES)
    assert packed["terms"].count("urn:a") == 1
    back = unpack_triples(json.loads(json.dumps(packed)), IRI_PREDICATES, "test")
    assert back == triples
    assert [type(o) for _, _, o in back[1:4]] == [float, int, bool]


@pytest.mark.parametrize(
    ("packed", "reason"),
    [
        ([], "exactly 'terms' and 'triples'"),
        ({"terms": [1], "triples": []}, "list of IRIs"),
        ({"terms": ["urn:a"], "triples": [[0, 0]]}, "triple 0"),
        ({"terms": ["urn:a", TYPE], "triples": [[0, 1, 5]]}, "index into 'terms'"),
        ({"terms": ["urn:a", X], "triples": [[0, 1, None]]}, "string, number or boolean"),
        ({"terms": ["urn:a", X], "triples": [[0, 9, 1.0]]}, "indices"),
        ({"terms": ["urn:a", X], "triples": [[True, 1, 1.0]]}, "indices"),
    ],
)
def test_malformed_packed_triples_are_refused(packed: object, reason: str) -> None:
    with pytest.raises(RequestError, match=reason):
        unpack_triples(packed, IRI_PREDICATES, "tell")


def test_payloads_carry_the_format_and_fields_are_checked() -> None:
    data = dumps({"id": ":pallet"})
    assert json.loads(data)["format"] == FORMAT
    request = loads(data, "ask element")
    assert fields(request, "ask element", {"id": str}) == {"id": ":pallet"}
    with pytest.raises(RequestError, match="not JSON"):
        loads(b"{not json", "x")
    with pytest.raises(RequestError, match="not UTF-8"):
        loads(b"\xff\xfe", "x")
    with pytest.raises(RequestError, match="JSON object"):
        loads(b"[1, 2]", "x")
    with pytest.raises(RequestError, match="format"):
        loads(b'{"format": 2}', "x")
    with pytest.raises(RequestError, match="unknown field"):
        fields({"format": 1, "id": "a", "frame": "b"}, "x", {"id": str})
    with pytest.raises(RequestError, match="missing field 'id'"):
        fields({"format": 1}, "x", {"id": str})
    with pytest.raises(RequestError, match="must be str"):
        fields({"format": 1, "id": 5}, "x", {"id": str})
    with pytest.raises(RequestError, match="must be int"):
        fields({"format": 1, "base": True}, "x", {"base": int})


def test_commits_round_trip() -> None:
    commit = Commit("e1", 7, (("urn:a", X, 2.0),), (("urn:a", X, 1.0),), 12.5)
    assert decode_commit(loads(encode_commit(commit, IRI_PREDICATES), "change"), IRI_PREDICATES) == commit


def test_error_replies_raise_the_class_the_server_raised() -> None:
    cases = [
        (SanityCheckError("tree", ":a", "needs a parent"), SanityCheckError, "needs a parent"),
        (CycleError(":a", "through :b"), CycleError, "through :b"),
        (UnknownElementError(":nothing"), UnknownElementError, ":nothing"),
        (ConflictError("changed since 3", (":a",), 5), ConflictError, "changed since 3"),
        (KeyError("unknown prefix 'x:'"), RequestError, "unknown prefix"),
        (ZeroDivisionError("boom"), Exception, "ZeroDivisionError: boom"),
    ]
    for raised, expected, text in cases:
        with pytest.raises(expected, match=text) as info:
            raise_error(error_payload(raised), "tell")
        if isinstance(raised, SanityCheckError):
            assert (info.value.check, info.value.element) == (raised.check, raised.element)
        if isinstance(raised, ConflictError):
            assert info.value.elements == (":a",) and info.value.version == 5


def test_only_select_and_ask_pass_the_form_check() -> None:
    assert query_form("PREFIX x: <urn:x#>\n# comment\nSELECT ?s WHERE {}") == "SELECT"
    assert query_form("  ask { ?s ?p ?o }") == "ASK"
    assert query_form("BASE <urn:b> INSERT DATA { <a> <b> <c> }") == "INSERT"
    assert query_form("CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }") == "CONSTRUCT"


def test_sessions_stay_on_loopback_with_scouting_off(tmp_path) -> None:
    keys = WorldKeys("lab")
    config = server_config(keys)
    setting = lambda c, key: json.loads(c.get_json(key))  # noqa: E731
    assert setting(config, "listen/endpoints") == ["tcp/127.0.0.1:7447"]
    assert setting(config, "scouting/multicast/enabled") is False
    assert setting(config, "scouting/gossip/enabled") is False
    assert setting(config, "access_control/enabled") is False  # no users, no rules: loopback only
    client = client_config(WorldAddress.parse("zenoh://127.0.0.1:7448/lab"))
    assert setting(client, "mode") == "client"
    assert setting(client, "connect/endpoints") == ["tcp/127.0.0.1:7448"]


def test_access_rules_deny_tells_to_read_only_users(tmp_path) -> None:
    users = tmp_path / "users.txt"
    users.write_text("writer:w-pass\nreader:r-pass\n")
    assert read_users(users) == ["writer", "reader"]
    rules = access_rules(WorldKeys("lab"), ["writer", "reader"], ["reader"])
    no_tell = next(r for r in rules["rules"] if r["id"] == "no-tell")  # type: ignore[index, union-attr]
    assert no_tell["key_exprs"] == [
        "skiros/lab/wm/tell",
        "skiros/lab/wm/*/tell/*",
        "skiros/lab/runs/*/control",
        "skiros/lab/skills/*/*/start",  # starting and controlling skills on the world's skill managers
        "skiros/lab/skills/*/*/control",
    ]
    assert no_tell["permission"] == "deny"
    bad = tmp_path / "bad.txt"
    bad.write_text("writer\n")
    with pytest.raises(Exception, match=r"bad.txt:1: expected 'user:password'"):
        read_users(bad)
    with pytest.raises(Exception, match="need --auth"):
        server_config(WorldKeys("lab"), read_only=["reader"])
    with pytest.raises(Exception, match="not in"):
        server_config(WorldKeys("lab"), auth=users, read_only=["nobody"])
