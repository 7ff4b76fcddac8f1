"""Analytical modal bridges: frequencies, normalisation, continuous beams."""

import numpy as np
import pytest

from fe_update.vbi import beam_bridge

L, EI, M = 25.0, 8.323e9, 2303.0


def test_simply_supported_modes_are_exact_and_mass_normalised():
    """Reference: Euler-Bernoulli closed form f_k = (k pi/L)^2 sqrt(EI/m)/(2 pi) and
    int m phi_j phi_k dx = delta_jk (trapezoidal quadrature, 20001 points)."""
    b = beam_bridge(L, EI, M, n_modes=5, damping_ratio=0.02)
    k = np.arange(1, 6)
    np.testing.assert_allclose(
        b.frequencies_hz, (k * np.pi / L) ** 2 * np.sqrt(EI / M) / (2 * np.pi), rtol=1e-14
    )
    x = np.linspace(0, L, 20001)
    phi = b.vertical(x)
    gram = M * np.trapezoid(phi[:, :, None] * phi[:, None, :], x, axis=0)
    np.testing.assert_allclose(gram, np.eye(5), atol=1e-8)
    assert np.all(b.vertical(np.array([-1.0, L + 1.0])) == 0.0)


def test_two_equal_spans_first_two_frequencies():
    """Reference: two equal continuous spans (Blevins 1979, Table 8-1 / 8-2): mode 1 is the
    single simply supported span's mode (f = (pi/L)^2 sqrt(EI/m)/2pi), mode 2 is the
    clamped-pinned span with beta L = 3.92660. Hermite FE, 40 elements/span: within 1e-4."""
    b = beam_bridge(None, EI, M, n_modes=2, spans_m=[L, L])
    f_ss = (np.pi / L) ** 2 * np.sqrt(EI / M) / (2 * np.pi)
    f_cp = (3.926602312 / L) ** 2 * np.sqrt(EI / M) / (2 * np.pi)
    assert b.frequencies_hz[0] == pytest.approx(f_ss, rel=1e-4)
    assert b.frequencies_hz[1] == pytest.approx(f_cp, rel=1e-4)
    # mode 1 is antisymmetric: zero ordinate over the middle support, opposite in the spans
    phi = b.vertical(np.array([L / 2, L, 1.5 * L]))[:, 0]
    assert abs(phi[1]) < 1e-10 * abs(phi[0]) and phi[0] == pytest.approx(-phi[2], rel=1e-6)


def test_continuous_beam_static_moment_over_support():
    """Reference: three-moment equation for two equal spans: a unit force at mid-span 1 gives
    the support moment -3PL/32; the modal static sum with 30 modes is within 2 %."""
    b = beam_bridge(None, EI, M, n_modes=30, spans_m=[L, L])
    phi_load = b.vertical(np.array([L / 2]))[0]
    q_static = phi_load / (2 * np.pi * b.frequencies_hz) ** 2
    moment_support = b.moment(np.array([L]))[0] @ q_static
    assert moment_support == pytest.approx(-3 * L / 32, rel=0.02)


def test_torsion_modes():
    """Reference: uniform torsion with fork supports, f_k = (k/2L) sqrt(GJ/I_p); ordinate
    y theta_k with int I_p theta^2 dx = 1."""
    b = beam_bridge(L, EI, M, n_modes=2, GJ_Nm2=3e9, polar_mass_kg_m=2e4, n_torsion_modes=2)
    np.testing.assert_allclose(
        b.frequencies_hz[2:], np.arange(1, 3) / (2 * L) * np.sqrt(3e9 / 2e4), rtol=1e-14
    )
    x = np.linspace(0, L, 20001)
    theta = b.vertical(x, 1.0)[:, 2]
    assert 2e4 * np.trapezoid(theta**2, x) == pytest.approx(1.0, rel=1e-8)
    assert b.vertical(np.array([5.0]), -2.0)[0, 2] == pytest.approx(-2 * theta[4000], rel=1e-9)


def test_continuous_beam_frequencies_converge_at_the_hermite_rate():
    """Reference: two equal spans (Blevins 1979, Table 8-1): mode 1 = simply supported span,
    mode 2 = clamped-pinned span (beta L = 3.92660). The beam is built from the FE core's frame
    element and sparse assembly; halving the element size divides the frequency error by
    2^4 (cubic Hermite, consistent mass: error O(h^4)); observed rate 3.87-3.98 (2, 4, 8
    elements per span), asserted within 3.8-4.2."""
    exact = np.array([np.pi, 3.926602312]) ** 2 / L**2 * np.sqrt(EI / M) / (2 * np.pi)
    err = []
    for n_el in (2, 4, 8):
        b = beam_bridge(None, EI, M, n_modes=2, spans_m=[L, L], elements_per_span=n_el)
        err.append(b.frequencies_hz / exact - 1.0)
    err = np.array(err)
    assert np.all(err > 0)  # consistent mass: an upper bound (Rayleigh-Ritz)
    rate = np.log2(err[:-1] / err[1:])
    assert np.all((rate > 3.8) & (rate < 4.2)), rate
