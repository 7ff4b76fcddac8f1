"""``fe_update.identify.refine`` against known answers: a linear least-squares problem
(Levenberg-Marquardt), AR(1) series (integrated autocorrelation time) and a Gaussian target
(the importance-sampled posterior). Each residual function here is a plain linear map, so the
references are closed forms or numpy / scipy solvers, never the code under test."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear
from scipy.stats import norm

from fe_update.identify.priors import ParameterPrior, PriorSet
from fe_update.identify.refine import (
    autocorrelation_time,
    levenberg_marquardt,
    refine_posterior,
)


class LinearResiduals:
    """r(theta) = (y - A theta) / sigma for a batch of theta (b, p) -> (b, n, 1); the shape
    convention of :class:`fe_update.identify.refine.RecordResiduals` (one sensor)."""

    def __init__(self, A, y, sigma=1.0):
        self.A, self.y, self.sigma = A, y, sigma

    def __call__(self, theta):
        theta = np.atleast_2d(theta)
        return ((self.y[None] - theta @ self.A.T) / self.sigma)[..., None]


def flat_priors(lower, upper):
    """Uniform priors; lower <= 0 keeps the internal coordinate equal to theta (no log)."""
    return PriorSet(parameters=tuple(ParameterPrior(name=f"p{i}", lower=lo, upper=hi)
                                     for i, (lo, hi) in enumerate(zip(lower, upper))))


def design(n=400, seed=0):
    """A well-conditioned but correlated 3-parameter design: 1, t, sin(3 t) on [0, 2]."""
    t = np.linspace(0.0, 2.0, n)
    A = np.column_stack([np.ones(n), t, np.sin(3.0 * t)])
    theta_true = np.array([1.5, -0.7, 0.4])
    y = A @ theta_true + 0.05 * np.random.default_rng(seed).standard_normal(n)
    return A, y


def test_levenberg_marquardt_linear_least_squares_matches_lstsq():
    """Reference: numpy.linalg.lstsq and the normal equations A^T A theta = A^T y. From a
    start far from the optimum, LM reaches the least-squares solution to 1e-6 (relative to
    the parameter scale), the residual at the end is y - A theta_hat, and the returned
    Jacobian of r = y - A theta is -A (finite differences are exact on a linear map)."""
    A, y = design()
    theta_ls, *_ = np.linalg.lstsq(A, y, rcond=None)
    theta_ne = np.linalg.solve(A.T @ A, A.T @ y)
    np.testing.assert_allclose(theta_ls, theta_ne, rtol=1e-10)
    pri = flat_priors([-10.0] * 3, [10.0] * 3)
    z, r, jac, iters = levenberg_marquardt(LinearResiduals(A, y), pri, np.array([5.0, 4.0, -6.0]))
    np.testing.assert_allclose(z, theta_ls, atol=1e-6)
    np.testing.assert_allclose(r[:, 0], y - A @ z, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(jac, -A, rtol=1e-6, atol=1e-6)
    assert 1 <= iters < 25


def test_levenberg_marquardt_respects_a_bound():
    """Reference: scipy.optimize.lsq_linear with the same bounds. With an orthogonal design
    (columns of a discrete cosine basis) the parameters decouple, so clipping at the bound is
    the exact bounded optimum: the bounded parameter sits on its bound, the others at their
    unbounded values."""
    n = 300
    k = np.arange(n)
    A = np.column_stack([np.cos(np.pi * j * (k + 0.5) / n) for j in range(3)])
    y = A @ np.array([2.0, 1.0, -0.5]) + 0.01 * np.random.default_rng(1).standard_normal(n)
    lower, upper = np.array([-5.0, -5.0, -5.0]), np.array([1.2, 5.0, 5.0])
    ref = lsq_linear(A, y, bounds=(lower, upper), tol=1e-12).x
    z, *_ = levenberg_marquardt(LinearResiduals(A, y), flat_priors(lower, upper),
                                np.zeros(3))
    assert z[0] == pytest.approx(1.2, abs=1e-12)
    np.testing.assert_allclose(z, ref, atol=1e-6)


def ar1(rho, n, n_series, rng):
    """n_series independent stationary AR(1) series x_t = rho x_{t-1} + e_t, shape (n, s)."""
    e = rng.standard_normal((n, n_series))
    x = np.empty_like(e)
    x[0] = e[0] / np.sqrt(1.0 - rho**2)
    for t in range(1, n):
        x[t] = rho * x[t - 1] + e[t]
    return x


@pytest.mark.parametrize("rho", [0.3, 0.5, 0.7])
def test_autocorrelation_time_of_ar1(rho):
    """Reference: an AR(1) series has rho(l) = rho^l and the integrated autocorrelation time
    tau = 1 + 2 sum rho^l = (1 + rho) / (1 - rho). The estimator sums lags below the first
    one whose autocorrelation drops under 0.05 (lag L = the first l with rho^l < 0.05), so its
    expectation is the truncated closed form 1 + 2 sum_{l<L} rho^l; it matches that within
    4 Monte Carlo standard errors (Sokal's var(tau_hat) ~ 2 (2L + 1) tau^2 / N), and the full
    closed form within that plus the truncation bound 2 * 0.05 / (1 - rho). The rho values
    are chosen so that rho^(L-1) and rho^L are several sampling errors of rho_hat (~0.002
    here) away from 0.05, which makes the truncation lag itself deterministic."""
    x = ar1(rho, 200_000, 4, np.random.default_rng(7))
    tau = autocorrelation_time(x)
    lag_stop = int(np.ceil(np.log(0.05) / np.log(rho)))
    truncated = 1.0 + 2.0 * sum(rho**lag for lag in range(1, lag_stop))
    exact = (1.0 + rho) / (1.0 - rho)
    mc = np.sqrt(2.0 * (2 * lag_stop + 1) / x.size) * exact
    assert abs(tau - truncated) < 4.0 * mc
    assert abs(tau - exact) < 4.0 * mc + 2.0 * 0.05 / (1.0 - rho)


def test_autocorrelation_time_of_white_noise_is_one():
    """Reference: white noise has tau = 1 (rho(1) = 0); an alternating series (rho(1) = -1)
    also gives the lower bound 1."""
    assert autocorrelation_time(np.random.default_rng(3).standard_normal((5000, 2))) == 1.0
    alt = np.tile([1.0, -1.0], 500)[:, None]
    assert autocorrelation_time(alt) == 1.0


def gaussian_case(n=1000, seed=2):
    """Linear-Gaussian problem whose tempering factor is exactly 1: the residual at the
    optimum is an MA(1) series with negative lag-1 correlation (so the autocorrelation time
    is 1), orthogonal to the design, scaled to chi2_min = n - p (so chi2 / (n - p) = 1).
    The exact posterior with a flat prior is N(theta_hat, (A^T A)^-1)."""
    t = np.linspace(0.0, 1.0, n)
    A = np.column_stack([np.ones(n), t, t**2]) * np.array([8.0, 20.0, 40.0])
    rng = np.random.default_rng(seed)
    w = rng.standard_normal(n + 1)
    e = w[1:] - w[:-1]
    e -= A @ np.linalg.lstsq(A, e, rcond=None)[0]
    e *= np.sqrt((n - 3) / (e @ e))
    theta_hat = np.array([0.3, -1.0, 0.5])
    cov = np.linalg.inv(A.T @ A)
    return A, A @ theta_hat + e, theta_hat, cov, e


def test_importance_sampler_recovers_gaussian_posterior():
    """Reference: the closed-form Gaussian posterior N(theta_hat, (A^T A)^-1) of a linear
    model with unit noise and a flat prior (premises checked here with numpy: the residual's
    lag-1 correlation is negative, chi2_min = n - p). The importance-sampled mean lies within
    4 Monte Carlo standard errors sqrt(var / ESS) of theta_hat, the standard deviations within
    4 sqrt(1 / (2 ESS)) relative, the correlations within 0.05."""
    A, y, theta_hat, cov, e = gaussian_case()
    assert np.corrcoef(e[1:], e[:-1])[0, 1] < 0.0
    assert e @ e == pytest.approx(y.size - 3, rel=1e-12)
    pri = flat_priors([-50.0] * 3, [50.0] * 3)
    ref = refine_posterior(LinearResiduals(A, y), pri, np.zeros(3), 20_000,
                           np.random.default_rng(5))
    assert ref.scale == pytest.approx(1.0, rel=1e-9) and ref.tau == 1.0
    w = ref.weights
    mean = w @ ref.z
    dev = ref.z - mean
    est_cov = (dev * w[:, None]).T @ dev
    sd = np.sqrt(np.diag(cov))
    assert ref.ess > 5000
    assert np.all(np.abs(mean - theta_hat) < 4.0 * sd / np.sqrt(ref.ess))
    np.testing.assert_allclose(np.sqrt(np.diag(est_cov)), sd, rtol=4.0 / np.sqrt(2 * ref.ess))
    corr = cov / np.outer(sd, sd)
    est_corr = est_cov / np.outer(np.sqrt(np.diag(est_cov)), np.sqrt(np.diag(est_cov)))
    np.testing.assert_allclose(est_corr, corr, atol=0.05)


def test_importance_sampler_applies_the_prior_bound():
    """Reference: a Gaussian posterior truncated by the prior at the mode of its first
    coordinate. For z ~ N(mu, S) conditioned on z_0 >= mu_0 the means are
    mu_0 + s_0 sqrt(2 / pi) and mu_j + (S_j0 / S_00) s_0 sqrt(2 / pi) (half-normal mean and
    the regression of z_j on z_0), and P(z_0 < mu_0 + s_0) = (Phi(1) - 1/2) / (1/2). The
    bound is positive, so the sampler works in log theta_0 and the flat prior's Jacobian
    enters the weights: the check is on theta in natural units."""
    A, y, theta_hat, cov, _ = gaussian_case(seed=4)
    lower = np.array([theta_hat[0], -50.0, -50.0])
    pri = flat_priors(lower, [50.0] * 3)
    ref = refine_posterior(LinearResiduals(A, y), pri, theta_hat + 0.05, 40_000,
                           np.random.default_rng(9))
    w = ref.weights
    theta = pri.to_natural(ref.z)
    assert np.all(theta[w > 0, 0] >= theta_hat[0])
    s0 = np.sqrt(cov[0, 0])
    half = s0 * np.sqrt(2.0 / np.pi)
    expect = theta_hat + cov[:, 0] / cov[0, 0] * half
    mean = w @ theta
    sd = np.sqrt(np.diag(cov))
    assert np.all(np.abs(mean - expect) < 5.0 * sd / np.sqrt(ref.ess))
    frac = w @ (theta[:, 0] < theta_hat[0] + s0)
    assert frac == pytest.approx((norm.cdf(1.0) - 0.5) / 0.5, abs=4.0 / np.sqrt(ref.ess))
