"""The hub, as the app shares it (app/kit/state.py)."""

from __future__ import annotations

from app.kit.state import Key
from app.realtime.hub import Hub

HUB: Key[Hub] = Key("hub")  # a Hub, or a RedisHub with several processes
