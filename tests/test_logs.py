"""Issue 18: log lines say which request or session they belong to, as text or as JSON."""

from __future__ import annotations

import json
import logging

import httpx

from app.kit import logs


def record(message: str) -> logging.LogRecord:
    made = logging.LogRecord("insitu.test", logging.WARNING, __file__, 1, message, None, None)
    logs.Context().filter(made)
    return made


class TestFormats:
    def test_json_lines_carry_the_request_and_the_session(self):
        request, session = logs.request_id.set("abc123def456"), logs.session_id.set(7)
        try:
            line = json.loads(logs.Json().format(record("loop restarted")))
        finally:
            logs.request_id.reset(request)
            logs.session_id.reset(session)
        assert line["message"] == "loop restarted"
        assert (line["request_id"], line["session_id"], line["level"]) == (
            "abc123def456",
            7,
            "warning",
        )

    def test_text_lines_name_the_session_and_nothing_when_there_is_none(self):
        text = logs.Text("%(message)s")
        assert text.format(record("plain")) == "plain"
        token = logs.session_id.set(3)
        try:
            assert text.format(record("tick late")) == "tick late [session=3]"
        finally:
            logs.session_id.reset(token)


async def test_every_response_says_its_request_id(client: httpx.AsyncClient):
    fresh = await client.get("/healthz")
    assert len(fresh.headers["x-request-id"]) == 16
    kept = await client.get("/healthz", headers={"X-Request-ID": "proxy-id-0001"})
    assert kept.headers["x-request-id"] == "proxy-id-0001"
    odd = await client.get("/healthz", headers={"X-Request-ID": "bad id\twith tab"})
    assert odd.headers["x-request-id"] != "bad id\twith tab"
