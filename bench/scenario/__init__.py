"""Scenario files: declared sections, bounds and faults, validated when loaded (:mod:`.loader`);
``resolve_scenario("ball")`` finds a shipped one (:mod:`.resolve`)."""
from .resolve import resolve_scenario, scenarios_dir

__all__ = ["resolve_scenario", "scenarios_dir"]
