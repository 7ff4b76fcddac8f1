"""The error model of the default identification (``fe_update.identify.whole_record``)
against references: the inverse-Wishart marginal by numerical integration and by Monte
Carlo, Parseval's scaling on white noise, the magnitude adjustment on a correct and a
misspecified linear model, and the misfit verdicts."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, stats

from fe_update.identify.priors import ParameterPrior, PriorSet
from fe_update.identify.whole_record import (
    IdentificationFailure,
    RecordTarget,
    diagnostics,
    informed_adjustment,
    learning_rate,
)

FS = 100.0


def target(observed, forward=None, priors=None, noise_ratio=0.05, band_hz=2.5):
    return RecordTarget(forward, priors, observed, FS, noise_ratio, band_hz)


def test_band_energy_is_parseval_scaled():
    """Reference: white noise of covariance Sigma gives E[S_b] = m_b Sigma in every band
    (Parseval); averaged over 2000 records (about 26 000 degrees of freedom per band, a
    relative sampling error of about 1 %), S_b / m_b matches Sigma within 4 % of its
    largest entry."""
    sigma = np.array([[1.0, 0.6], [0.6, 2.0]])
    rng = np.random.default_rng(2)
    r = rng.multivariate_normal([0, 0], sigma, size=(2000, 256))
    t = target(np.ones((256, 2)))
    mean = t.band_energy(r).mean(axis=0) / t.m[:, None, None]
    np.testing.assert_allclose(mean, np.broadcast_to(sigma, mean.shape), atol=0.04 * 2.0)
    assert t.m.sum() == 256


def test_one_sensor_band_likelihood_is_the_integrated_gaussian():
    """Reference: with one sensor the inverse-Wishart prior IW(nu0, psi0) is the inverse
    gamma IG(nu0 / 2, psi0 / 2), and the band's marginal likelihood is the integral over
    sigma^2 of the Gaussian likelihood of its m real degrees of freedom times that prior,
    done here by scipy.integrate.quad over log sigma^2; the closed form matches to 1e-8 (relative)."""
    obs = np.random.default_rng(3).standard_normal((64, 1))
    t = target(obs)
    r = 0.3 * np.random.default_rng(4).standard_normal((1, 64, 1))
    ss = t.band_energy(r)
    ll = t.band_log_lik(ss)[0]
    a, b = 0.5 * t.nu0, 0.5 * t.psi0[0, 0]
    for j in (0, 3, t.n_bands - 1):
        m, s = t.m[j], ss[0, j, 0, 0]

        def log_f(u, m=m, s=s):  # v = exp(u): Gaussian likelihood x IG prior x dv/du
            v = np.exp(u)
            return (-0.5 * m * np.log(2 * np.pi * v) - 0.5 * s / v
                    + stats.invgamma.logpdf(v, a, scale=b) + u)

        grid = np.linspace(-30, 10, 4001)
        c = np.max(log_f(grid))
        val, _ = integrate.quad(lambda u, c=c: np.exp(log_f(u) - c), -40, 15, limit=400,
                                points=[grid[np.argmax(log_f(grid))]])
        val = np.log(val) + c
        assert ll[j] == pytest.approx(val, rel=1e-8)


def test_two_sensor_band_likelihood_matches_monte_carlo():
    """Reference: E over Sigma ~ IW(nu0, Psi0) (scipy.stats.invwishart, 400 000 draws) of
    the Gaussian likelihood of the band's real degrees of freedom; the closed form (matrix
    Student-t) lies within 0.02 of the log of that Monte Carlo mean."""
    obs = np.random.default_rng(5).standard_normal((40, 2))
    t = target(obs, noise_ratio=0.5, band_hz=10.0)
    rng = np.random.default_rng(6)
    x = rng.multivariate_normal([0, 0], [[0.02, 0.005], [0.005, 0.03]], size=int(t.m[1]))
    ss = (x.T @ x)[None, None]
    ss = np.repeat(ss, t.n_bands, axis=1)
    closed = t.band_log_lik(ss)[0, 1]
    draws = stats.invwishart.rvs(df=t.nu0, scale=t.psi0, size=400_000, random_state=7)
    inv = np.linalg.inv(draws)
    logdet = np.linalg.slogdet(draws)[1]
    log_g = (-0.5 * x.shape[0] * (2 * np.log(2 * np.pi) + logdet)
             - 0.5 * np.einsum("nij,ji->n", inv, x.T @ x))
    mc = np.log(np.mean(np.exp(log_g - log_g.max()))) + log_g.max()
    assert closed == pytest.approx(mc, abs=0.02)


class Linear:
    """prediction = theta[0] * u + theta[1] * w for two fixed signals (n, s); batch first."""

    def __init__(self, u, w):
        self.u, self.w = u, w

    def __call__(self, theta):
        theta = np.atleast_2d(theta)
        return theta[:, :1, None] * self.u[None] + theta[:, 1:2, None] * self.w[None]


def linear_case(misfit: float, seed: int):
    """Two broadband signals (3 sensors each) as the model's basis, white noise of 5 % of the
    signal; ``misfit``: the relative std of a random gain error of the first signal in every
    frequency band (what a model error does: the true transfer function differs from the
    model's by a frequency-dependent factor)."""
    rng = np.random.default_rng(seed)
    u = np.random.default_rng(100).standard_normal((256, 3))
    w = np.random.default_rng(101).standard_normal((256, 3))
    truth = np.array([1.0, 0.5])
    f = np.fft.rfftfreq(256, 1.0 / FS)
    gains = 1.0 + misfit * rng.standard_normal(int(f.max() / 2.5) + 1)
    u_true = np.fft.irfft(np.fft.rfft(u, axis=0) * gains[(f / 2.5).astype(int)][:, None],
                          n=256, axis=0)
    clean = truth[0] * u_true + truth[1] * w
    y = clean + 0.05 * np.std(clean) * rng.standard_normal(clean.shape)
    priors = PriorSet(parameters=(ParameterPrior(name="a", lower=-5, upper=5),
                                  ParameterPrior(name="b", lower=-5, upper=5)))
    return target(y, Linear(u, w), priors), truth


def posterior_moments(tg, truth):
    """Posterior mean and covariance on a fine grid around the truth (flat prior)."""
    a = np.linspace(truth[0] - 0.15, truth[0] + 0.15, 61)
    b = np.linspace(truth[1] - 0.15, truth[1] + 0.15, 61)
    A, B = np.meshgrid(a, b, indexing="ij")
    z = np.column_stack([A.ravel(), B.ravel()])
    ll = tg.log_lik(tg.evaluate(z))
    w = np.exp(ll - ll.max())
    w /= w.sum()
    mean = w @ z
    d = z - mean
    return mean, (d * w[:, None]).T @ d


def test_learning_rate_is_one_for_a_correct_model_and_below_for_a_wrong_one():
    """Reference: the magnitude adjustment's defining property (Pauli et al. 2011): E[J] = H
    for a correctly specified likelihood, so eta ~ 1 (here, median over 8 noise draws in
    [0.6, 1]); a 10 % band-to-band gain error of the model (each band then points to
    another value of the first parameter) makes eta clearly smaller (median < 0.5), and with
    the adjusted posterior std sqrt(var / eta) at least 6 of the 8 estimates lie within 2 std
    of the truth, while fewer do with the unadjusted std."""
    etas, z_raw, z_adj = {}, [], []
    for misfit in (0.0, 0.1):
        vals = []
        for seed in range(8):
            tg, truth = linear_case(misfit, seed)
            mean, cov = posterior_moments(tg, truth)
            eta = learning_rate(tg, mean, cov)
            vals.append(eta)
            if misfit > 0:
                sd = np.sqrt(cov[0, 0])
                z_raw.append(abs(mean[0] - truth[0]) / sd)
                z_adj.append(abs(mean[0] - truth[0]) / (sd / np.sqrt(eta)))
        etas[misfit] = float(np.median(vals))
    print("median learning rates", etas, "|z| raw", np.round(z_raw, 1), "adjusted",
          np.round(z_adj, 1))
    assert 0.6 <= etas[0.0] <= 1.0
    assert etas[0.1] < 0.5
    assert np.mean(np.array(z_adj) < 2.0) >= 0.75 > np.mean(np.array(z_raw) < 2.0)


def test_learning_rate_leaves_out_a_direction_only_the_prior_informs():
    """Reference: the learning rate of the same records with two parameters. A third
    parameter, on which the prediction does not depend, has a normal prior N(0, 0.2^2), so
    its posterior is that prior; the posterior's mean and covariance are estimated from 400
    draws, as the sampler's particles give them, so the record's share of the precision
    along it comes out near 0, a little above or below. eta must equal the two-parameter
    value from the same draws within 2 % in all 8 cases (a 10 % band-to-band gain error of the
    model). The plain p / tr(H^-1 J), which inverted that share, gave eta at its floor of
    0.02 in 3 of the 8 cases and about 1.4 x too large in the other 5."""
    for seed in range(8):
        tg, truth = linear_case(0.1, seed)
        mean, cov = posterior_moments(tg, truth)
        c = ParameterPrior(name="c", lower=-5, upper=5, scale="normal", mean=0.0, std=0.2)
        tg3 = target(tg.observed, tg.forward,
                     PriorSet(parameters=tg.priors.parameters + (c,)))
        full = np.zeros((3, 3))
        full[:2, :2], full[2, 2] = cov, c.std**2
        x = np.random.default_rng(seed).multivariate_normal(np.r_[mean, 0.0], full, size=400)
        m, v = x.mean(axis=0), np.cov(x.T)
        two = learning_rate(tg, m[:2], v[:2, :2])
        assert learning_rate(tg3, m, v) == pytest.approx(two, rel=0.02), seed


def test_informed_adjustment_is_the_plain_trace_when_every_direction_is_informed():
    """Reference: the plain formula p / tr(H^-1 J), H = cov^-1 - P0, by a linear solve, on
    20 random correlated cases (p = 5, a normal prior's curvature on two parameters, each
    direction's share of the precision at least 0.3); and p / tr(cov J) without priors.
    Agreement to 1e-8 (relative)."""
    rng = np.random.default_rng(11)
    for _ in range(20):
        a = rng.standard_normal((5, 5))
        precision = a @ a.T + 0.5 * np.eye(5)
        p0 = np.zeros((5, 5))
        p0[1, 1], p0[3, 3] = 0.3 * precision[1, 1], 0.2 * precision[3, 3]
        cov = np.linalg.inv(precision + p0)
        b = rng.standard_normal((5, 8))
        J = b @ b.T
        h = np.linalg.eigvalsh(np.eye(5) - np.linalg.cholesky(cov).T @ p0
                               @ np.linalg.cholesky(cov))
        assert h.min() >= 0.3
        plain = 5 / np.trace(np.linalg.solve(np.linalg.inv(cov) - p0, J))
        assert informed_adjustment(cov, p0, J) == pytest.approx(plain, rel=1e-8)
        assert informed_adjustment(cov, 0 * p0, J) == pytest.approx(5 / np.trace(cov @ J),
                                                                   rel=1e-8)


def test_learning_rate_does_not_depend_on_a_normal_prior_of_an_informed_parameter():
    """Reference: the learning rate under flat priors of the same records. The rate belongs
    to the likelihood, not to the prior: a normal prior on the second parameter, centred at
    the posterior mean with the likelihood's posterior std (so the record holds about half
    of the posterior precision along it), with the posterior covariance (cov^-1 + P0)^-1,
    must give the same eta within 3 % in all 8 cases (a 10 % band-to-band gain error)."""
    for seed in range(8):
        tg, truth = linear_case(0.1, seed)
        mean, cov = posterior_moments(tg, truth)
        b = ParameterPrior(name="b", lower=-5, upper=5, scale="normal", mean=float(mean[1]),
                           std=float(np.sqrt(cov[1, 1])))
        tg_b = target(tg.observed, tg.forward,
                      PriorSet(parameters=(tg.priors.parameters[0], b)))
        p0 = np.diag([0.0, 1.0 / b.std**2])
        cov_b = np.linalg.inv(np.linalg.inv(cov) + p0)
        assert learning_rate(tg_b, mean, cov_b) == pytest.approx(
            learning_rate(tg, mean, cov), rel=0.03), seed


def test_diagnostics_fit_verdicts_and_failure():
    """Reference: constructed records. The true parameters of the linear case fit (misfit
    ratio ~ the 5 % noise, verdict 'fits'); a record 20 x larger than the prediction
    cannot be explained and raises IdentificationFailure naming the check list; a record
    with a sensor replaced by unrelated noise is reported as not fitting at that sensor."""
    tg, truth = linear_case(0.0, 1)
    d = diagnostics(tg, truth, np.repeat(truth[None], 5, axis=0), ("A", "B", "C"))
    assert d.fits and np.all(d.misfit < 0.1) and "fits the record" in d.verdict
    assert d.band.shape == (2,) + tg.observed.shape
    bad = target(20 * tg.observed + 3.0, tg.forward, tg.priors)
    with pytest.raises(IdentificationFailure) as err:
        diagnostics(bad, truth, truth[None], ("A", "B", "C"))
    assert "acceleration unit" in str(err.value) and set(err.value.misfit) == {"A", "B", "C"}
    mixed = tg.observed.copy()
    mixed[:, 2] = np.random.default_rng(9).standard_normal(mixed.shape[0])
    part = target(mixed, tg.forward, tg.priors)
    d = diagnostics(part, truth, truth[None], ("A", "B", "C"))
    assert not d.fits and "at C" in d.verdict and "A" not in d.verdict.split("check")[0]
