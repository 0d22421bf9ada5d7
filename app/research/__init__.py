"""Research: exports, the papers' analyses, replay; `load_bundle` reads an export into pandas."""

from app.research.bundle import load_bundle

__all__ = ["load_bundle"]
