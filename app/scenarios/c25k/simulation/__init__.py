"""Headless runs: whole sessions on the simulated clock with a scripted instructor."""
