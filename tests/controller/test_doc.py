"""docs/controller.md's table of default designs says what the code computes."""
from __future__ import annotations

import re

import pytest

from bench.controller.config import default_config
from bench.controller.gains import AXES, axis_models, closed_loop, step_overshoot
from support.paths import ROOT

DOC = ROOT / "docs" / "controller.md"


def table_rows() -> dict[str, list[float]]:
    text = DOC.read_text()
    table = text[text.index("Default designs"):]
    table = table[:table.index("\n\n", table.index("| subsystem |"))]
    rows = {}
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells[0] in AXES:
            rows[cells[0]] = [float(re.match(r"-?[\d.]+", c).group()) for c in cells[1:]]
    return rows


def test_the_gains_table_is_the_code():
    config = default_config()
    gains, models = config.gains(), axis_models(config.plant)
    rows = table_rows()
    assert set(rows) == set(AXES)
    for axis in AXES:
        g, m, design = gains[axis], models[axis], config.axes[axis]
        omega_b, zeta, omega_n, inertia, K_m, k, K_p, K_v, loop_zeta, overshoot = rows[axis]
        assert (omega_b, zeta) == (design.omega_b, design.zeta), axis
        assert omega_n == pytest.approx(g.omega_n, abs=5e-4), axis
        assert inertia == pytest.approx(m.inertia, rel=5e-3) and K_m == pytest.approx(g.K_m, rel=5e-3), axis
        assert k == pytest.approx(g.k, abs=5e-3), axis
        assert K_p == pytest.approx(g.K_p, rel=6e-3) and K_v == pytest.approx(g.K_v, rel=6e-3), axis
        _, zeta_cl = closed_loop(g, m)                 # line 4 as printed: the loop's damping, not the design's
        assert loop_zeta == pytest.approx(zeta_cl, abs=5e-3), axis
        assert overshoot == pytest.approx(100 * step_overshoot(zeta_cl), abs=0.05), axis
