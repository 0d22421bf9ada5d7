"""Benchmarks and load tools, on the top floor: they may import any part; no part imports them."""
