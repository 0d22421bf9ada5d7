"""The web edge (app/web/): security headers on every response, body limits, 422s that do not
echo their input, and text no database can store refused before any route sees it."""

from __future__ import annotations

import json
import logging
import re
from collections.abc import AsyncIterator
from typing import Any

import httpx
import pytest
from fastapi import FastAPI
from sqlalchemy import text
from sqlalchemy.exc import DBAPIError

from app.auth.models import Role
from app.web.headers import DOCS_PATHS, INLINE_SCRIPT, PAGE_POLICY, inline_script_hashes
from app.web.limits import LIMITS, READING_BYTES, BodyLimitMiddleware, largest_reading, limit_for
from app.web.pages import FRONTEND
from tests.conftest import sign_in

INLINE_HANDLER = re.compile(rb"<[^>]*\son[a-z]+\s*=", re.IGNORECASE)  # onclick=, onload=


def page_routes(app: FastAPI) -> list[str]:
    """Every GET route without path parameters: the pages, the API's lists, /healthz, /docs."""
    paths = []
    routes = list(app.routes)
    while routes:
        route = routes.pop(0)
        if hasattr(route, "original_router"):  # FastAPI's included router, unflattened
            routes.extend(route.original_router.routes)
            continue
        methods = getattr(route, "methods", None) or set()
        path = getattr(route, "path", "")
        if "GET" in methods and "{" not in path:
            paths.append(path)
    return paths


class TestSecurityHeaders:
    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_every_html_page_carries_the_strict_policy(
        self, app: FastAPI, client: httpx.AsyncClient
    ) -> None:
        headers = await sign_in(client, Role.ADMIN)
        pages = []
        for path in page_routes(app):
            answer = await client.get(path, headers=headers, follow_redirects=False)
            # /readyz answers 503 here by design: this app's engine never started (no lifespan)
            assert answer.status_code < 500 or (path, answer.status_code) == ("/readyz", 503), path
            assert answer.headers["x-frame-options"] == "DENY", path
            assert answer.headers["x-content-type-options"] == "nosniff", path
            assert answer.headers["referrer-policy"] == "no-referrer", path
            if answer.headers.get("content-type", "").startswith("text/html"):
                pages.append(path)
                policy = answer.headers["content-security-policy"]
                if path in DOCS_PATHS:
                    continue  # their own policy: TestDocsPolicy
                assert policy == PAGE_POLICY, path
                assert "'unsafe-inline'" not in policy
                assert INLINE_SCRIPT.search(answer.content) is None, path  # nothing the CSP blocks
                assert b" style=" not in answer.content and b"<style" not in answer.content, path
                assert INLINE_HANDLER.search(answer.content) is None, path
        # the seven pages and Swagger's two, found from the routes rather than listed here
        assert {
            "/teach",
            "/kiosk",
            "/robot",
            "/nonogram",
            "/companion",
            "/research",
            "/participants",
        } <= set(pages)

    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_errors_static_files_and_the_api_carry_them_too(
        self, client: httpx.AsyncClient
    ) -> None:
        for path in ("/static/teach.js", "/no/such/page", "/api/participants", "/healthz"):
            answer = await client.get(path)
            assert answer.headers["x-frame-options"] == "DENY", path
            assert "frame-ancestors 'none'" in answer.headers["content-security-policy"], path
        refused = await client.post("/api/auth/login", content=b"x" * (64 * 1024))
        assert refused.status_code == 413
        assert refused.headers["x-content-type-options"] == "nosniff"

    def test_the_page_policy_forbids_what_an_injected_tag_needs(self) -> None:
        rules = dict(rule.split(" ", 1) for rule in PAGE_POLICY.split("; "))
        assert rules["script-src"] == "'self'"
        assert rules["object-src"] == "'none'"
        assert rules["base-uri"] == "'none'"
        assert rules["frame-ancestors"] == "'none'"
        assert "unsafe" not in PAGE_POLICY


# Every way a script turns a string into markup; vendored libraries are reviewed on update.
MARKUP_SINKS = re.compile(
    r"\.(innerHTML|outerHTML)\s*\+?=|insertAdjacentHTML|document\.write|DOMParser"
    r"|createContextualFragment|setHTML|srcdoc"
)


class TestPagesParseNoMarkup:
    def test_no_page_script_turns_text_into_markup(self) -> None:
        scripts = sorted(p for p in FRONTEND.rglob("*.js") if "vendor" not in p.parts)
        assert len(scripts) >= 10
        found = [
            f"{script.relative_to(FRONTEND)}:{n}: {line.strip()}"
            for script in scripts
            for n, line in enumerate(script.read_text().splitlines(), 1)
            if MARKUP_SINKS.search(line)
        ]
        assert found == []

    def test_the_sink_pattern_catches_what_the_tablet_once_did(self) -> None:
        once = 'b.innerHTML = `<b style="font-size:24px">${s.info?.display_name ?? ""}</b>`;'
        assert MARKUP_SINKS.search(once)
        assert MARKUP_SINKS.search("h.insertAdjacentHTML('beforeend', x)")
        assert not MARKUP_SINKS.search('el("b", { text: s.info?.display_name ?? "" })')


class TestDocsPolicy:
    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_swagger_runs_its_own_inline_script_by_hash_only(
        self, client: httpx.AsyncClient
    ) -> None:
        answer = await client.get("/docs")
        assert answer.status_code == 200
        scripts = INLINE_SCRIPT.findall(answer.content)
        assert scripts, "Swagger UI is started by an inline script"
        policy = answer.headers["content-security-policy"]
        script_src = next(r for r in policy.split("; ") if r.startswith("script-src"))
        assert inline_script_hashes(answer.content) in script_src
        assert "'unsafe-inline'" not in script_src
        assert "frame-ancestors 'none'" in policy

    def test_a_hash_allows_exactly_that_script(self) -> None:
        # sha256("alert(1)") in base64, worked out with `printf 'alert(1)' | openssl sha256 -binary`
        assert inline_script_hashes(b"<script>alert(1)</script>") == (
            "'sha256-bhHHL3z2vDgxUt0W3dWQOrprscmda2Y5pLsLg4GF+pI='"
        )
        assert inline_script_hashes(b'<script src="/x.js"></script>') == ""


async def _call(
    app: Any, *, headers: list[tuple[bytes, bytes]], chunks: list[bytes], path: str
) -> tuple[int, int]:
    """Runs `app` on a POST whose body arrives in `chunks`; the status and the chunks it read."""
    read = 0
    status = 0

    async def receive() -> dict[str, Any]:
        nonlocal read
        read += 1
        if read > len(chunks):
            return {"type": "http.disconnect"}
        return {"type": "http.request", "body": chunks[read - 1], "more_body": read < len(chunks)}

    async def send(message: dict[str, Any]) -> None:
        nonlocal status
        if message["type"] == "http.response.start":
            status = message["status"]

    scope = {"type": "http", "method": "POST", "path": path, "headers": headers}
    await app(scope, receive, send)
    return status, read


async def _reads_everything(scope: Any, receive: Any, send: Any) -> None:
    while (await receive()).get("more_body"):
        pass
    await send({"type": "http.response.start", "status": 200, "headers": []})
    await send({"type": "http.response.body", "body": b""})


class TestBodyLimits:
    async def test_a_declared_length_over_the_limit_is_refused_before_reading(self) -> None:
        limited = BodyLimitMiddleware(_reads_everything)
        status, read = await _call(
            limited,
            headers=[(b"content-length", str(20 * 2**20).encode())],  # 20 MiB, as in the issue
            chunks=[b"x" * 2**20] * 20,
            path="/api/auth/login",
        )
        assert (status, read) == (413, 0)

    async def test_a_chunked_body_is_cut_off_at_the_first_chunk_past_the_limit(self) -> None:
        limited = BodyLimitMiddleware(_reads_everything)
        chunk = b"x" * 4096
        # /api/participants allows 16 KiB: chunks 1-4 are 16 KiB, the 5th passes it
        status, read = await _call(
            limited, headers=[], chunks=[chunk] * 1000, path="/api/participants"
        )
        assert (status, read) == (413, 5)
        status, read = await _call(
            limited, headers=[], chunks=[chunk] * 4, path="/api/participants"
        )
        assert (status, read) == (200, 4)

    def test_each_route_family_has_its_limit(self) -> None:
        assert limit_for("/api/auth/login") == 16 * 1024
        assert limit_for("/api/participants") == 16 * 1024
        assert limit_for("/api/participants/3/survey") == 16 * 1024
        assert limit_for("/api/devices/pair") == 16 * 1024
        assert limit_for("/api/sessions/12/readings") == READING_BYTES
        assert limit_for("/api/studies") == 256 * 1024
        assert limit_for("/anything/else") == 256 * 1024
        assert all(limit.why for limit in LIMITS)

    def test_the_readings_limit_holds_the_largest_reading_even_pretty_printed(self) -> None:
        largest = largest_reading()
        assert 500 < len(largest) < READING_BYTES
        assert len(json.dumps(json.loads(largest), indent=2).encode()) < READING_BYTES

    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_a_few_megabytes_get_413_on_every_route_family(
        self, client: httpx.AsyncClient
    ) -> None:
        body = b'{"pad": "' + b"x" * (4 * 2**20) + b'"}'  # 4 MiB: the issue's 20 MB, smaller
        for path in ("/api/auth/login", "/api/participants", "/api/studies", "/api/devices/pair"):
            answer = await client.post(path, content=body)
            assert answer.status_code == 413, path
            assert len(answer.content) < 200

        async def streamed() -> AsyncIterator[bytes]:  # no Content-Length: counted as it comes
            for _ in range(64):
                yield b"x" * 65536

        answer = await client.post("/api/studies", content=streamed())
        assert answer.status_code == 413

    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_the_largest_reading_is_not_refused_for_its_size(
        self, client: httpx.AsyncClient
    ) -> None:
        answer = await client.post(
            "/api/sessions/1/readings", content=json.dumps(json.loads(largest_reading()), indent=2)
        )
        assert answer.status_code == 401  # judged by its (missing) device token, not its size


class TestValidationErrors:
    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_a_422_does_not_repeat_a_large_body(self, client: httpx.AsyncClient) -> None:
        headers = await sign_in(client, Role.RESEARCHER)
        body = {"pad": "x" * 200_000, "padding": ["y" * 1000] * 40}  # ~240 KB, under 256 KiB
        answer = await client.post("/api/studies", json=body, headers=headers)
        assert answer.status_code == 422
        assert len(answer.content) < 2000  # FastAPI's own answer: ~240 KB, the input once more
        detail = answer.json()["detail"]
        missing = next(e for e in detail if e["type"] == "missing")
        assert missing["loc"] == ["body", "name"]
        assert "input" not in missing  # an object is not repeated
        assert all(len(e.get("input", "")) <= 100 for e in detail)

    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_many_errors_are_bounded_and_counted(self, client: httpx.AsyncClient) -> None:
        headers = await sign_in(client, Role.INSTRUCTOR)
        ratings = {f"a{i}": "z" * 5 for i in range(1000)}  # 1000 wrong ratings, ~14 KB
        answer = await client.put(
            "/api/participants/1/survey", json={"ratings": ratings}, headers=headers
        )
        assert answer.status_code == 422
        detail = answer.json()["detail"]
        assert len(detail) == 21
        assert detail[-1] == {
            "loc": ["body"],
            "msg": "and 980 more errors",
            "type": "too_many_errors",
        }
        assert all(set(e) >= {"loc", "msg", "type"} for e in detail)

    @pytest.mark.parametrize("backend", ["sqlite"], indirect=True)
    async def test_a_string_input_is_cut_to_an_excerpt(self, client: httpx.AsyncClient) -> None:
        headers = await sign_in(client, Role.INSTRUCTOR)
        answer = await client.post(
            "/api/participants", json={"code": "c" * 10_000}, headers=headers
        )
        assert answer.status_code == 422
        code = next(e for e in answer.json()["detail"] if e["loc"] == ["body", "code"])
        assert code["input"] == "c" * 100


# Text a database cannot store, as a client sends it: a NUL anywhere, a lone surrogate in JSON.
NUL = "P\x00"
SURROGATE = "\ud800"


def _example(schema: dict[str, Any], components: dict[str, Any]) -> Any:
    """A value that fits `schema` well enough to reach the route: the other fields of a case."""
    if "$ref" in schema:
        return _example(components[schema["$ref"].rsplit("/", 1)[1]], components)
    for key in ("anyOf", "oneOf", "allOf"):
        if key in schema:
            options = [s for s in schema[key] if s.get("type") != "null"]
            return _example(options[0], components)
    if "enum" in schema:
        return schema["enum"][0]
    if "const" in schema:
        return schema["const"]
    kind = schema.get("type")
    if kind == "object":
        properties = schema.get("properties", {})
        return {name: _example(properties[name], components) for name in schema.get("required", [])}
    return {"integer": 1, "number": 0.5, "boolean": True, "array": [], "string": "x"}.get(
        str(kind), "x"
    )


def _strings(schema: dict[str, Any], components: dict[str, Any]) -> list[str]:
    """The top-level string properties of a body schema."""
    if "$ref" in schema:
        return _strings(components[schema["$ref"].rsplit("/", 1)[1]], components)
    names = []
    for name, prop in schema.get("properties", {}).items():
        options = prop.get("anyOf", [prop])
        if any(o.get("type") == "string" or ("$ref" not in o and "enum" in o) for o in options):
            names.append(name)
    return names


def odd_text_cases(app: FastAPI) -> list[tuple[str, str, dict[str, Any]]]:
    """Every string input of every route in the OpenAPI schema, each once with NUL and, in JSON,
    once with a lone surrogate; the other inputs as the schema wants them."""
    spec = app.openapi()
    components = spec.get("components", {}).get("schemas", {})
    cases = []
    for path, operations in spec["paths"].items():
        for method, operation in operations.items():
            params = operation.get("parameters", [])
            path_values = {p["name"]: _example(p["schema"], components) for p in params}
            url = path.format(**{k: v for k, v in path_values.items() if "{" + k + "}" in path})
            for p in params:
                if p["in"] in ("query", "path") and p["schema"].get("type") in ("string", None):
                    query = {q["name"]: "x" for q in params if q["in"] == "query"}
                    target = url
                    if p["in"] == "query":
                        query[p["name"]] = NUL
                    else:
                        target = path.format(**{**path_values, p["name"]: "P%00"})
                    cases.append((method, target, {"params": query}))
            content = operation.get("requestBody", {}).get("content", {})
            for kind, body in content.items():
                example = _example(body["schema"], components)
                for name in _strings(body["schema"], components):
                    for odd in (NUL, SURROGATE) if kind == "application/json" else (NUL,):
                        value = {**example, name: odd}
                        if kind == "application/json":
                            cases.append((method, url, {"content": json.dumps(value)}))
                        else:
                            cases.append((method, url, {"data": value}))
    return cases


class TestOddText:
    async def test_every_string_input_refuses_nul_and_lone_surrogates(
        self, app: FastAPI, client: httpx.AsyncClient, backend: str
    ) -> None:
        headers = await sign_in(client, Role.ADMIN)
        cases = odd_text_cases(app)
        for method, url, request in cases:
            answer = await client.request(method.upper(), url, headers=headers, **request)
            assert answer.status_code == 422, (method, url, request, answer.text[:300])
            assert answer.json()["detail"][0]["type"] == "odd_text", (method, url, answer.text)
        # the login form, participants, studies, pairing, curves, replay, exports: all in there
        assert len(cases) >= 25
        urls = {url for _, url, _ in cases}
        assert {"/api/auth/login", "/api/devices/pair", "/api/research/replay"} <= urls

    async def test_the_issue_s_examples(self, client: httpx.AsyncClient, backend: str) -> None:
        headers = await sign_in(client, Role.ADMIN)
        pair = await client.post(
            "/api/devices/pair",
            content=b'{"code": "\\ud800"}',
            headers={"content-type": "application/json"},
        )
        assert pair.status_code == 422
        assert pair.json()["detail"] == [
            {
                "loc": ["body", "code"],
                "msg": "text may not contain a lone surrogate (U+D800 to U+DFFF)",
                "type": "odd_text",
            }
        ]
        login = await client.post(
            "/api/auth/login", data={"username": "a\x00@t.lab", "password": "x"}
        )
        assert login.status_code == 422
        export = await client.get("/api/export/sessions?participant=P%00", headers=headers)
        assert export.status_code == 422
        assert export.json()["detail"][0]["loc"] == ["query", "participant"]
        key = await client.post("/api/research/replay", content=b'{"\\u0000": 1}', headers=headers)
        assert key.status_code == 422  # keys too
        assert (await client.get("/api/participants/1%00", headers=headers)).status_code == 422

    async def test_a_valid_pair_and_odd_text_elsewhere_are_left_alone(
        self, client: httpx.AsyncClient, backend: str
    ) -> None:
        headers = await sign_in(client, Role.INSTRUCTOR)
        created = await client.post(
            "/api/participants",
            headers=headers,
            json={
                "code": "E01",
                "display_name": "Zoë 😀 \\u0000 literally",  # an escaped backslash, not a NUL
                "icon": "fox",
                **{k: 0.5 for k in ("extroversion", "agreeableness", "conscientiousness")},
                **{k: 0.5 for k in ("emotional_stability", "openness", "activity_level")},
                **{k: 0.5 for k in ("elaboration_self", "elaboration_expert")},
                "resting_heart_rate": 60,
            },
        )
        assert created.status_code == 201, created.text
        assert created.json()["display_name"] == "Zoë 😀 \\u0000 literally"


class TestNoPersonalDataInLogs:
    async def test_a_failed_statement_names_no_parameter(
        self, app: FastAPI, backend: str, caplog: pytest.LogCaptureFixture
    ) -> None:
        secret = "Zebedee Quartermaine, extroversion 0.93"
        log = logging.getLogger("insitu")
        with caplog.at_level(logging.ERROR):
            try:
                async with app.state.database.connect() as connection:
                    await connection.execute(
                        text("INSERT INTO no_such_table (name) VALUES (:name)"), {"name": secret}
                    )
            except DBAPIError:
                log.exception("a statement failed")  # as the server logs a 500's traceback
        (record,) = caplog.records
        assert record.exc_info is not None
        assert "no_such_table" in caplog.text  # the statement is there, to debug by
        assert secret not in caplog.text and "Quartermaine" not in caplog.text
        assert "[SQL parameters hidden due to hide_parameters=True]" in caplog.text
