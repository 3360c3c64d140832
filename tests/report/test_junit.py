"""junit.xml of a run: values, limits, units and time on every case; seed in the classname;
an aborted run's bounds skipped; an expected failure skipped like an xfail."""
from __future__ import annotations

from bench.report.junit import build

BOUNDS = [
    {"name": "depth", "metric": "rmse_depth_m", "value": 0.02, "limit": 0.03, "comparator": "le", "unit": "m",
     "passed": True},
    {"name": "roll", "metric": "rmse_roll_rad", "value": 0.007, "limit": 0.005, "comparator": "le", "unit": "rad",
     "passed": False},
    {"name": "tries", "metric": "grasp_tries", "value": 2, "limit": [1, 6], "comparator": "in", "unit": "1",
     "passed": True},
]


def summary(**extra):
    return {"scenario": "esc_dead", "seed": 7, "verdict": "fail", "wall_time_s": 3.0, "sim_time_s": 16.0,
            "bounds": BOUNDS, **extra}


def cases(s):
    return build(s).getroot().find("testsuite").findall("testcase")


def test_every_case_has_value_limit_unit_time_and_the_seed():
    found = cases(summary())
    assert [c.get("classname") for c in found] == ["udrobot.esc_dead.seed7"] * 3
    assert [c.get("time") for c in found] == ["1.000"] * 3
    props = [{p.get("name"): p.get("value") for p in c.iter("property")} for c in found]
    assert props[0] == {"metric": "rmse_depth_m", "value": "0.02", "limit": "0.03", "comparator": "le", "unit": "m"}
    assert props[2]["limit"] == "[1, 6]"
    assert found[1].find("failure").get("message") == "rmse_roll_rad = 0.007 rad, limit <= 0.005 rad"


def test_an_aborted_run_skips_its_bounds():
    suite = build(summary(verdict="error", error="interrupted", sim_time_s=8.0)).getroot().find("testsuite")
    assert ((suite.get("tests"), suite.get("errors"), suite.get("failures"), suite.get("skipped"))
            == ("4", "1", "0", "3"))
    skipped = [c.find("skipped").get("message") for c in suite.findall("testcase") if c.find("skipped") is not None]
    assert all(m.startswith("the run aborted at t = 8 s") for m in skipped)


def test_an_expected_failure_is_skipped_not_failed():
    suite = build(summary(expect="fail")).getroot().find("testsuite")
    assert suite.get("failures") == "0" and suite.get("skipped") == "1"
    assert suite.find("testcase[@name='roll']/skipped").get("message").startswith("expected failure: ")


def test_the_metrics_table_has_units():
    from bench.report.html import metrics_table

    page = metrics_table({"rmse": {"depth_m": 0.04, "yaw_rad": 0.1}, "max_overshoot_pct": 12.0, "grasp_tries": 2})
    assert "<th>unit</th>" in page.replace(' class="num"', "") or ">unit<" in page
    rows = page.split("<tr")
    assert any("rmse.depth_m" in r and ">m<" in r for r in rows)
    assert any("rmse.yaw_rad" in r and ">rad<" in r for r in rows)
    assert any("max_overshoot_pct" in r and ">%<" in r for r in rows)
