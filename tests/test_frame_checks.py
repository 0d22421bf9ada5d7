"""Issue 35: the frame checks every command passes (size, nesting) skip their slow path when a
frame cannot fail them, and still refuse every frame that does."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.realtime.connection import Encoded, encode
from app.realtime.protocol import MAX_DEPTH, MAX_MESSAGE_BYTES, CommandError, _parse


def nested(depth: int) -> str:
    return '{"id": 1, "type": "ping", "x": ' + "[" * (depth - 1) + "]" * (depth - 1) + "}"


class TestFrameChecks:
    def test_as_deep_as_allowed_is_parsed(self):
        assert _parse(nested(MAX_DEPTH))["type"] == "ping"

    def test_one_level_deeper_is_refused(self):
        with pytest.raises(CommandError) as refused:
            _parse(nested(MAX_DEPTH + 1))
        assert refused.value.code == "invalid_format"

    def test_brackets_inside_strings_do_not_count_as_nesting(self):
        frame = json.dumps({"id": 1, "type": "ping", "note": "[{" * 40})
        assert _parse(frame)["note"] == "[{" * 40

    def test_a_frame_over_the_limit_in_bytes_but_not_in_characters_is_refused(self):
        pad = "é" * (MAX_MESSAGE_BYTES // 2)  # two bytes each in UTF-8
        frame = '{"id": 1, "type": "ping", "pad": "' + pad + '"}'
        assert len(frame) < MAX_MESSAGE_BYTES < len(frame.encode())
        with pytest.raises(CommandError) as refused:
            _parse(frame)
        assert refused.value.code == "too_large"

    def test_a_reading_needs_neither_walk(self):
        frame = '{"id": 3, "type": "reading.submit", "session_id": 1, "reading": {"kind": "speed"}}'
        assert _parse(frame)["reading"] == {"kind": "speed"}

    def test_the_shared_encoder_writes_compact_json_that_reads_back(self):
        message = {"id": 2, "type": "result", "success": True, "result": {"a": [1.5, None, "é"]}}
        text = encode(message)
        assert json.loads(text) == message
        assert text == '{"id":2,"type":"result","success":true,"result":{"a":[1.5,null,"é"]}}'

    def test_the_shared_encoder_writes_what_a_browser_can_parse(self):
        # json.dumps wrote NaN and Infinity, which JSON.parse refuses; keys that are not strings
        # and numpy's numbers are written as json.dumps wrote them, or as their values
        odd = {"x": float("nan"), "y": float("inf"), 3: np.float64(0.25), "z": np.arange(2)}
        text = encode(odd)
        assert text == '{"x":null,"y":null,"3":0.25,"z":[0,1]}'
        assert encode(Encoded(type="event", seq=4)) == '{"type":"event","seq":4}'
        assert Encoded(type="event", seq=4).text == '{"type":"event","seq":4}'
