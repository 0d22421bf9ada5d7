"""Scenarios that run on insitu: each brings its task, state, action space and policy."""
