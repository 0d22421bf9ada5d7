"""Research: exports for the researchers' own tools (analyses and replay are still to come)."""
