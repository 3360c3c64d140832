"""Properties of the twin's building blocks that hold for any state (kinematics (1)-(4), M, C)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bench.fmu import Payload
from bench.twin import Twin, rotation_i_to_b, skew, submerged_fraction, submerged_integral

angle = st.floats(-math.pi, math.pi)
pitch = st.floats(-1.4, 1.4)
speed = st.floats(-3.0, 3.0)
TWIN = Twin()


@given(angle, pitch, angle)
def test_rotation_is_orthonormal_and_maps_the_down_axis(phi, theta, psi):
    R = rotation_i_to_b(phi, theta, psi)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    # the NED down axis in {b}: third column of R_I^B, (-sin theta, sin phi cos theta, cos phi cos theta)
    np.testing.assert_allclose(R[:, 2], [-math.sin(theta), math.sin(phi) * math.cos(theta),
                                         math.cos(phi) * math.cos(theta)], atol=1e-12)


@given(angle, pitch, angle, st.lists(speed, min_size=6, max_size=6))
def test_kinematics_inverts_nu_equals_J_eta_dot(phi, theta, psi, nu):
    """(4): nu = J(R_I^B) eta' with J = diag(R_I^B, T(eta_2)) of (3) and T of (2)."""
    state = np.array([0.0, 0.0, 5.0, phi, theta, psi, *nu])
    eta_dot = TWIN.derivatives(state, [0.0] * 4)[:6]
    T = np.array([[1.0, 0.0, -math.sin(theta)],
                  [0.0, math.cos(phi), math.cos(theta) * math.sin(phi)],
                  [0.0, -math.sin(phi), math.cos(theta) * math.cos(phi)]])
    np.testing.assert_allclose(rotation_i_to_b(phi, theta, psi) @ eta_dot[:3], nu[:3], atol=1e-9)
    np.testing.assert_allclose(T @ eta_dot[3:], nu[3:], atol=1e-9)


payloads = st.builds(Payload, st.floats(0.0, 2.0), st.floats(0.0, 0.002),
                     st.tuples(st.floats(-0.2, 0.2), st.floats(-0.2, 0.2), st.floats(0.0, 0.4)),
                     st.floats(0.0, 1.0), st.floats(0.0, 5.0))


@settings(max_examples=50)
@given(payloads, st.lists(speed, min_size=6, max_size=6))
def test_M_is_symmetric_positive_definite_and_C_does_no_work(payload, nu):
    twin = Twin()
    twin.set_payload(payload)
    np.testing.assert_allclose(twin.M, twin.M.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(twin.M) > 0.0)
    nu = np.array(nu)
    assert nu @ twin.coriolis(nu) == pytest.approx(0.0, abs=1e-9 * (1.0 + nu @ twin.M @ nu))


def test_the_payload_enters_M_as_a_point_mass_at_its_position():
    twin, loaded = Twin(), Twin()
    payload = Payload(0.5, 0.0, (0.1, -0.05, 0.25), added_mass_kg=0.2)
    loaded.set_payload(payload)
    r, mu = np.array(payload.position_b_m), 0.7
    expected = np.block([[mu * np.eye(3), -mu * skew(r)], [mu * skew(r), mu * (r @ r * np.eye(3) - np.outer(r, r))]])
    np.testing.assert_allclose(loaded.M - twin.M, expected, atol=1e-12)


@given(st.floats(-0.3, 0.3))
def test_the_surface_fraction_is_smooth_and_integrates(z):
    h = 0.2
    s = submerged_fraction(z, h)
    assert 0.0 <= s <= 1.0
    eps = 1e-6
    derivative = (submerged_integral(z + eps, h) - submerged_integral(z - eps, h)) / (2 * eps)
    assert derivative == pytest.approx(s, abs=1e-6)
    assert submerged_fraction(-h / 2, h) == 0.0 and submerged_fraction(h / 2, h) == 1.0


def test_bad_twin_input_is_named():
    with pytest.raises(ValueError, match="'mass' is not a \\[plant\\] parameter"):
        Twin({"mass": 1.0})
    with pytest.raises(ValueError, match="h_int = 0.01 s"):
        Twin(h_int=0.01)
    with pytest.raises(ValueError, match="'depth' is not one of"):
        Twin(start={"depth": 1.0})
