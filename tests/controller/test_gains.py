"""Algorithm 1 gains against values computed by hand, and the law (21)."""
import math

import pytest

from bench import params
from bench.controller.gains import AxisModel, Line4, algorithm1, axis_models, closed_loop, natural_frequency
from bench.controller.law import AxisLaw, Reference, ReferenceModel, wrap_angle


def test_natural_frequency_by_hand():
    # zeta = 1/sqrt(2): 1 - 1 + sqrt(1 - 2 + 2) = 1, so omega_n = omega_b
    assert natural_frequency(3.0, 1 / math.sqrt(2)) == pytest.approx(3.0, rel=1e-12)
    # zeta = 0.8: sqrt(1 - 1.28 + sqrt(1.6384 - 2.56 + 2)) = sqrt(-0.28 + 1.0384597) = 0.8708963
    assert natural_frequency(1.0, 0.8) == pytest.approx(1.0 / 0.8708963, rel=1e-6)
    # zeta = 0.5: sqrt(0.5 + sqrt(1.25)) = 1.2720196
    assert natural_frequency(2.0, 0.5) == pytest.approx(2.0 / 1.2720196, rel=1e-6)


def test_algorithm1_by_hand():
    # m = 10, K_m = 4, K = 2, K_l = 1; omega_b = 2 rad/s, zeta = 0.5
    model = AxisModel("test", inertia=10.0, added=4.0, stiffness=2.0, linear_damping=1.0, quadratic_damping=99.0)
    g = algorithm1(2.0, 0.5, model, Line4.LINEAR)
    omega_n = 1.5723027                       # 2 / 1.2720196
    assert g.omega_n == pytest.approx(omega_n, rel=1e-6)
    assert g.K_m == 4.0                       # line 2: the added inertia
    assert g.K_p == pytest.approx(14.0 * omega_n**2 - 2.0, rel=1e-6)   # 32.610 N/m
    assert g.K_p == pytest.approx(32.6099, rel=1e-4)
    assert g.K_v == pytest.approx(2 * 0.5 * omega_n * 14.0 - 1.0, rel=1e-6)  # 21.012 N s/m
    assert g.K_v == pytest.approx(21.0122, rel=1e-4)
    assert g.k == 2.0                         # feedforward = restoring stiffness: unit DC gain


def test_algorithm1_line_4_as_printed_subtracts_the_quadratic_coefficient():
    model = AxisModel("test", inertia=10.0, added=4.0, stiffness=2.0, linear_damping=1.0, quadratic_damping=3.0)
    g = algorithm1(2.0, 0.5, model)                            # the default reading
    assert g.K_v == pytest.approx(2 * 0.5 * 1.5723027 * 14.0 - 3.0, rel=1e-6)     # 19.012
    assert g.K_p == algorithm1(2.0, 0.5, model, Line4.LINEAR).K_p                 # line 3 the same
    wn, z = closed_loop(g, model)                              # the loop: less damping than designed
    assert wn == pytest.approx(g.omega_n) and z == pytest.approx((19.0122 + 1.0) / (2 * 14.0 * wn), rel=1e-4)
    with pytest.raises(ValueError, match="line 4 subtracts the quadratic damping"):
        algorithm1(2.0, 0.5, AxisModel("test", 10.0, 4.0, 2.0, 1.0, 50.0))       # K_v < 0


def test_axis_models_from_robot_parameters():
    p = params.load().values("plant")
    models = axis_models(p)
    assert models["depth"].inertia == pytest.approx(p["m"] + p["Z_wdot"])
    assert models["depth"].added == p["Z_wdot"] and models["depth"].stiffness == 0.0
    assert models["roll"].inertia == pytest.approx(2 * p["Ixx"]) and models["roll"].added == p["Ixx"]
    assert models["pitch"].stiffness == pytest.approx(p["m"] * p["g"] * (p["r_com_z"] - p["r_cob_z"]))
    assert models["yaw"].stiffness == 0.0 and models["yaw"].linear_damping == p["K_lr"]


def test_the_yaw_design_knows_no_cable():
    """The paper's controller has no cable model ((20): tau_cable "is unknown"; Sec. 7.2): yaw's K of
    Algorithm 1 line 3 is 0, the feedforward k is 0, and the gains do not move with tether_k."""
    p = params.load().values("plant")
    g = algorithm1(1.5, 0.8, axis_models(p)["yaw"])
    assert g.k == 0.0 and g.K_p == pytest.approx((2 * p["Izz"] + p["Izz"]) * g.omega_n**2)
    assert algorithm1(1.5, 0.8, axis_models({**p, "tether_k": 5.0, "tether_bias": 1.0})["yaw"]) == g


def test_a_stiffness_the_controller_does_not_know_stiffens_the_loop():
    model = AxisModel("yaw", 0.2, 0.1, 0.0, 0.03, 0.5)
    g = algorithm1(1.5, 0.8, model)
    wn, z = closed_loop(g, model, unmodelled_stiffness=0.05)
    assert wn == pytest.approx(math.sqrt((g.K_p + 0.05) / 0.3))
    assert z == pytest.approx((g.K_v + 0.03) / (2 * math.sqrt((g.K_p + 0.05) * 0.3)))


def test_closed_loop_design_and_ablation():
    model = AxisModel("depth", 13.8, 7.8, 0.0, 3.4, 24.0)
    g = algorithm1(1.0, 0.8, model, Line4.LINEAR)
    wn, z = closed_loop(g, model)
    assert wn == pytest.approx(g.omega_n) and z == pytest.approx(0.8)
    wn0, z0 = closed_loop(g, model, acceleration_feedback=False)
    ratio = math.sqrt((13.8 + 7.8) / 13.8)
    assert wn0 == pytest.approx(g.omega_n * ratio) and z0 == pytest.approx(0.8 * ratio)


@pytest.mark.parametrize("omega_b, zeta", [(0.0, 0.7), (1.0, -0.1), (math.nan, 0.7)])
def test_bad_design_is_rejected(omega_b, zeta):
    with pytest.raises(ValueError, match="expected a finite number > 0"):
        natural_frequency(omega_b, zeta)


def test_design_that_needs_negative_gain_is_rejected():
    stiff = AxisModel("roll", 0.12, 0.06, 50.0, 0.03, 0.5)
    with pytest.raises(ValueError, match="roll.*K_p"):
        algorithm1(1.0, 0.8, stiff)


def test_law_21_terms():
    model = AxisModel("test", 10.0, 4.0, 2.0, 1.0, 0.0)
    g = algorithm1(2.0, 0.5, model)
    law = AxisLaw(g)
    ref = Reference(1.0, 0.2, 0.3)
    tau = law(0.5, -0.1, 0.4, ref)
    assert tau == pytest.approx(g.k * 1.0 - (g.K_p * -0.5 + g.K_v * -0.3) - g.K_m * 0.1)
    assert AxisLaw(g, acceleration_feedback=False)(0.5, -0.1, 0.4, ref) == pytest.approx(tau + g.K_m * 0.1)
    assert AxisLaw(g, bias=0.5)(0.5, -0.1, 0.4, ref) == pytest.approx(tau + 0.5)


def test_yaw_error_is_wrapped():
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    law = AxisLaw(algorithm1(1.5, 0.8, AxisModel("yaw", 0.2, 0.1, 0.0, 0.03, 0.5)), wrap=True)
    # at 179 deg with reference -179 deg the error is -2 deg, not 358 deg: a small positive torque
    tau = law(math.radians(179), 0.0, 0.0, Reference(math.radians(-179)))
    assert tau == pytest.approx(law.gains.K_p * math.radians(2))


def test_reference_model_is_critically_damped():
    model = ReferenceModel(2.0)
    model.reset(0.0)
    values = [model.update(0.01 * k, 1.0) for k in range(601)]
    xs = [r.x for r in values]
    assert max(xs) <= 1.0 + 1e-9                            # no overshoot
    # the double pole's step response 1 - (1 + w t) e^{-w t} at t = 1 s
    assert xs[100] == pytest.approx(1 - 3 * math.exp(-2.0), abs=1e-9)
    assert values[-1].x_dot == pytest.approx(0.0, abs=1e-3)
