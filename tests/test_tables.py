"""bench.tables: the one validator of TOML tables, used by the scenario loader and the controller's configuration."""
from __future__ import annotations

from dataclasses import dataclass

import pytest

from bench.controller.config import ConfigError, load_config
from bench.errors import BadInput
from bench.scenario.schema import ScenarioError
from bench.tables import Rule, TableError, check_value, parse, rules_from_hints


@dataclass(frozen=True)
class Design:
    omega_b: float
    zeta: float = 0.8
    feedback: bool = True
    reference_omega: float | None = None
    name: str = "depth"


RULES = rules_from_hints(Design, omega_b={"unit": "rad/s", "minimum": 0.0, "exclusive_minimum": True})


def test_both_input_kinds_raise_table_errors_naming_file_key_and_expectation(tmp_path):
    assert issubclass(ScenarioError, TableError) and issubclass(ConfigError, TableError)
    assert issubclass(TableError, BadInput) and issubclass(TableError, ValueError)
    scenario = ScenarioError("s.toml", "[object].mass_kg", "a number > 0 (kg)", -1)
    assert str(scenario) == "s.toml: [object].mass_kg: expected a number > 0 (kg), got -1"
    path = tmp_path / "ctl.toml"
    path.write_text("[controller]\nstatus_rate_hz = -1\n")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert (info.value.path, info.value.key, info.value.expected) == (str(path), "[controller].status_rate_hz",
                                                                      "a number > 0 (Hz)")
    assert str(TableError("x.toml: cannot read it")) == "x.toml: cannot read it"      # a file, not a key


def test_rules_from_hints_follow_the_annotations_and_refuse_what_they_cannot_read():
    assert RULES["omega_b"] == Rule(float, "rad/s", minimum=0.0, exclusive_minimum=True)
    assert (RULES["feedback"].kind, RULES["name"].kind) == (bool, str)
    assert RULES["reference_omega"] == Rule(float, optional=True)
    with pytest.raises(TypeError, match="lacks"):
        rules_from_hints(Design, omega=dict(unit="rad/s"))

    @dataclass(frozen=True)
    class Odd:
        gains: tuple = ()
    with pytest.raises(TypeError, match="Odd.gains: no rule"):
        rules_from_hints(Odd)


def test_parse_with_given_rules_defaults_and_the_sources_of_keys():
    design = parse(Design, {"zeta": 0.5, "reference_omega": "off"}, "ctl.toml", "[controller.depth]", rules=RULES,
                   values={"omega_b": 1.5})
    assert design == Design(omega_b=1.5, zeta=0.5, reference_omega=None)
    with pytest.raises(TableError, match=r"^--set depth\.zeta=x: \[controller\.depth\]\.zeta: expected a number, "
                                         r"got 'x'$"):
        parse(Design, {"zeta": "x"}, "ctl.toml", "[controller.depth]", rules=RULES, values={"omega_b": 1.5},
              sources={"zeta": "--set depth.zeta=x"})
    missing = r"^ctl\.toml: \[d\]\.omega_b: expected a number > 0 \(rad/s\) \(missing key\)$"
    with pytest.raises(ConfigError, match=missing):
        parse(Design, {}, "ctl.toml", "[d]", rules=RULES, error=ConfigError)
    with pytest.raises(TableError, match=r"\[d\]\.colour: expected one of the keys feedback, name, omega_b, "
                                         r"reference_omega, zeta \(unknown key\)"):
        parse(Design, {"omega_b": 1.0, "colour": 1}, "ctl.toml", "[d]", rules=RULES)


def test_optional_values_take_none_words_and_others_do_not():
    optional = Rule(float, "Hz", minimum=0.0, exclusive_minimum=True, optional=True)
    assert [check_value(v, optional, "f", "k") for v in ("none", "OFF", "", 2)] == [None, None, None, 2.0]
    assert optional.describe() == "a number > 0 or none (Hz)"
    with pytest.raises(TableError, match="expected a number"):
        check_value("none", Rule(float), "f", "k")
