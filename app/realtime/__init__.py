"""Realtime transport: channels, connections and the websocket envelope. Knows no domain."""
