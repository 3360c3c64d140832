"""Helpers shared by the test modules (not tests; the fixtures are in tests/conftest.py)."""
