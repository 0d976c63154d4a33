"""Planner plugins used by the tests, loaded as ``tests.plugins.<module>:<Class>``."""
