"""What a page may send: every malformed message is a MessageError that says what is wrong."""

from __future__ import annotations

import json

import pytest

from skiros.monitor.messages import MAX_MESSAGE_BYTES, MessageError, parse_request


def test_a_good_request_is_parsed_with_its_fields_and_id() -> None:
    request = parse_request(json.dumps({"type": "answer", "request": 7, "prompt": 2, "answer": "continue"}))
    assert request.type == "answer" and request.request == 7 and request.fields == {"prompt": 2, "answer": "continue"}


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("not json", "not JSON"),
        ("[1, 2]", "JSON object"),
        ('{"no": "type"}', "unknown message type None"),
        ('{"type": "launch_missiles"}', "unknown message type 'launch_missiles'"),
        ('{"type": "answer", "prompt": 1}', "missing field 'answer'"),
        ('{"type": "answer", "prompt": "1", "answer": "continue"}', "field 'prompt' must be int, got str"),
        ('{"type": "answer", "prompt": true, "answer": "continue"}', "field 'prompt' must be int, got bool"),
        ('{"type": "pause", "now": true}', "unknown field(s) now"),
        ('{"type": "seek", "t": "soon"}', "field 't' must be int or float"),
        ('{"type": "pause", "request": [1]}', "'request' must be a string or a number"),
    ],
)
def test_malformed_messages_say_what_is_wrong(text: str, says: str) -> None:
    with pytest.raises(MessageError, match=pytest.importorskip("re").escape(says)):
        parse_request(text)


def test_a_message_too_large_is_refused_before_parsing() -> None:
    with pytest.raises(MessageError, match="too large"):
        parse_request(" " * (MAX_MESSAGE_BYTES + 1))


def test_the_error_keeps_the_request_id() -> None:
    with pytest.raises(MessageError) as caught:
        parse_request('{"type": "start_task", "request": "r1"}')
    assert caught.value.request == "r1"
