"""Exercise sessions and their append-only event log."""
