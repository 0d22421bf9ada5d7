"""/docs, /redoc and /favicon.ico from this server's own files (the gym may be offline).

FastAPI's own /docs and /redoc load Swagger UI and ReDoc from jsDelivr, so offline they were blank
(issue 23, item 19); the same pages, built by FastAPI's helpers, point at `frontend/vendor/`.
"""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.openapi.docs import (
    get_redoc_html,
    get_swagger_ui_html,
    get_swagger_ui_oauth2_redirect_html,
)
from fastapi.responses import FileResponse, HTMLResponse

from app.settings import ROOT

VENDOR = "/static/vendor"
FAVICON = ROOT / "frontend" / "favicon.ico"
router = APIRouter(include_in_schema=False)


@router.get("/docs")
async def swagger(request: Request) -> HTMLResponse:
    """Swagger UI on the OpenAPI schema, its script and stylesheet vendored."""
    return get_swagger_ui_html(
        openapi_url=request.app.openapi_url,
        title=f"{request.app.title} · API",
        oauth2_redirect_url="/docs/oauth2-redirect",
        swagger_js_url=f"{VENDOR}/swagger-ui/swagger-ui-bundle.js",
        swagger_css_url=f"{VENDOR}/swagger-ui/swagger-ui.css",
        swagger_favicon_url="/favicon.ico",
    )


@router.get("/docs/oauth2-redirect")
async def swagger_redirect() -> HTMLResponse:
    """Where Swagger UI's sign-in returns to."""
    return get_swagger_ui_oauth2_redirect_html()


@router.get("/redoc")
async def redoc(request: Request) -> HTMLResponse:
    """ReDoc on the OpenAPI schema, its bundle vendored and no web fonts."""
    return get_redoc_html(
        openapi_url=request.app.openapi_url,
        title=f"{request.app.title} · API",
        redoc_js_url=f"{VENDOR}/redoc/redoc.standalone.js",
        redoc_favicon_url="/favicon.ico",
        with_google_fonts=False,
    )


@router.get("/favicon.ico")
async def favicon() -> FileResponse:
    """The robot's face: browsers ask for it on every page."""
    return FileResponse(FAVICON, media_type="image/x-icon")
