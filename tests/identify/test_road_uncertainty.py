"""The survey's error carried into the posterior (fe_update.identify.road_uncertainty) and
the law of that error (fe_update.identify.survey: error_psd, stationary_draws,
RoadEstimate.error_draws)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate, signal

from fe_update.identify import survey
from fe_update.identify.priors import ParameterPrior, PriorSet
from fe_update.identify.road_uncertainty import road_spread
from fe_update.vbi.profile import RoadProfile, iso8608_gd_n0, iso8608_profiles
from fe_update.workbook import read_workbook

DATA = Path(__file__).resolve().parent / "data"
STEP, SIGMA = 0.1, 0.5e-3  # survey step (m) and error std (m)
#: class B roughness a = Gd(n0) n0^2 and the survey error's white PSD N = 2 sigma^2 step
CLASS_B = survey.SurveyFit(iso8608_gd_n0("B") * 0.1**2, 2 * SIGMA**2 * STEP, STEP)


def test_stationary_draws_have_the_asked_spectrum():
    """Reference: the variance is the PSD's integral (quadrature) and the Welch PSD of the
    draws the PSD itself (within 10 % over 0.1-4 cycles/m, 200 draws); white noise of
    N = 2 sigma^2 step has std sigma."""
    rng = np.random.default_rng(3)
    draws = survey.stationary_draws(CLASS_B.error_psd, 2000, STEP, 200, rng)
    var = integrate.quad(CLASS_B.error_psd, 0.0, 0.5 / STEP, limit=200, points=[0.01, 0.1])[0]
    assert draws.var() == pytest.approx(var, rel=0.05)
    f, p = signal.welch(draws, fs=1 / STEP, nperseg=256, axis=1)
    band = (f >= 0.1) & (f <= 4.0)
    assert np.allclose(p.mean(axis=0)[band], CLASS_B.error_psd(f[band]), rtol=0.1)
    white = survey.stationary_draws(lambda n: np.full_like(n, CLASS_B.noise_m3), 1000, STEP,
                                    50, rng)
    assert white.std() == pytest.approx(SIGMA, rel=0.02)


def test_error_psd_is_the_wiener_estimates_error():
    """Reference: Monte Carlo of the filter. 64 class-B roads of 200 m (ISO 8608 spectral
    representation), surveyed every 0.1 m with a 0.5 mm error and filtered by the Wiener
    gain of their true spectra: the PSD of road - estimate over the middle 100 m equals
    S_r N / (S_r + N) within 15 % over 0.1-4 cycles/m, and is below half the raw survey's
    error N where the road falls under the noise (4-5 cycles/m)."""
    rng = np.random.default_rng(11)
    x = np.arange(0.0, 200.0, STEP)
    roads = iso8608_profiles(x, "B", rng, 64, band=(0.01, 5.0))
    surveyed = roads + SIGMA * rng.standard_normal(roads.shape)
    mid = slice(500, 1500)
    err = np.array([r - survey.filtered_track(s, STEP, CLASS_B, 0.0)
                    for r, s in zip(roads, surveyed)])[:, mid]
    f, p = signal.welch(err, fs=1 / STEP, nperseg=200, axis=1)
    p = p.mean(axis=0)
    band = (f >= 0.1) & (f <= 4.0)
    assert np.allclose(p[band], CLASS_B.error_psd(f[band]), rtol=0.15)
    assert np.all(p[(f >= 4.0) & (f <= 5.0)] < 0.5 * CLASS_B.noise_m3)


@pytest.fixture(scope="module")
def acceptance_estimate():
    wb = read_workbook(DATA / "model1_seed1.xlsx")
    x = np.arange(-60.0, 93.0, 0.05)
    return wb.profile, survey.road_estimate(wb.profile, x, "cubic", 0.25)


def test_error_draws_follow_the_fit_on_the_grid(acceptance_estimate):
    """Reference: each track's own fit. The draws on the 0.05 m grid have the track's error
    PSD times the tyre patch's squared gain (Welch, 64 draws, within 20 % over 0.1-2
    cycles/m, below the spline's band edge), and the two tracks' errors are uncorrelated
    (each track is surveyed on its own)."""
    profile, est = acceptance_estimate
    draws = est.error_draws(64, np.random.default_rng(5))
    assert draws.shape == (64, 2, est.x_m.size)
    inside = (est.x_m > profile.chainage_m[0] + 5) & (est.x_m < profile.chainage_m[-1] - 5)
    for j, column in enumerate(("left_mm", "right_mm")):
        fit = est.column_fits[column]
        f, p = signal.welch(draws[:, j, inside], fs=20.0, nperseg=512, axis=1)
        band = (f >= 0.1) & (f <= 2.0)
        ref = fit.error_psd(f[band]) * survey.hann_patch_gain(f[band], 0.25) ** 2
        assert np.allclose(p.mean(axis=0)[band], ref, rtol=0.2)
    rho = np.corrcoef(draws[:, 0, inside].ravel(), draws[:, 1, inside].ravel())[0, 1]
    assert abs(rho) < 0.05


def test_a_centreline_survey_gives_both_wheels_the_same_error(acceptance_estimate):
    """A survey of the centreline only: both wheel tracks are that line (survey_tracks), so
    their errors are the same draw; a survey the Wiener estimate refused gives no draws."""
    profile, est = acceptance_estimate
    centre = replace(profile, left_mm=None, right_mm=None)
    d = survey.road_estimate(centre, est.x_m, "cubic", 0.25).error_draws(
        4, np.random.default_rng(1))
    assert np.array_equal(d[:, 0], d[:, 1]) and np.std(d) > 0
    assert survey.road_estimate(profile, est.x_m, "cubic", 0.25, wiener=False).error_draws(
        4, np.random.default_rng(1)) is None


class LinearTarget:
    """A record linear in the parameters and in the road, Gaussian error of std 1:
    ``y = A theta + G road`` (road flattened); the interface road_spread reads."""

    def __init__(self, a, g, observed, priors, road_batch=None):
        self.a, self.g, self.observed, self.priors = a, g, observed, priors
        self.road_batch = road_batch
        self.forward = self

    def on_roads(self, road):
        return LinearTarget(self.a, self.g, self.observed, self.priors, road)

    def __call__(self, theta):
        road = self.road_batch.elevation_m.reshape(self.road_batch.n_batch, -1)
        return (theta @ self.a.T + road @ self.g.T)[:, :, None]

    def band_energy(self, r):
        return r

    def band_log_lik(self, r):
        """One band: the whole record's Gaussian log-likelihood (b, 1)."""
        return -0.5 * np.sum(r * r, axis=(1, 2))[:, None]


def _linear_case(rng, prior_std=None, upper=1e3):
    """A LinearTarget of 3 parameters with 32 road-error draws; priors flat on [-1e3, upper]
    or normal N(0, prior_std^2) there."""
    n, p, n_x = 120, 3, 40
    a = rng.standard_normal((n, p))
    g = 0.3 * rng.standard_normal((n, 2 * n_x))
    road = RoadProfile(np.linspace(0.0, 10.0, n_x), np.zeros((1, 2, n_x)))
    errors = rng.standard_normal((32, 2, n_x))
    normal = {} if prior_std is None else {"scale": "normal", "mean": 0.0, "std": prior_std}
    priors = PriorSet(parameters=tuple(
        ParameterPrior(name=f"t{i}", lower=-1e3, upper=upper, **normal) for i in range(p)))
    return LinearTarget(a, g, rng.standard_normal((n, 1)), priors), road, errors


@pytest.mark.parametrize("eta", [1.0, 0.4])
@pytest.mark.parametrize("prior_std", [None, 0.05])
def test_road_spread_matches_the_linear_gaussian_closed_form(eta, prior_std):
    """Reference: the closed form of a linear-Gaussian model with a Gaussian input error,
    ``y = A theta + G (r_hat + e)``, prior flat or N(0, s^2 I) (precision P0): given r_hat
    the power posterior is N(m, C), C = (eta A'A + P0)^-1; a road error e moves its mean by
    -M e, M = C eta A' G, so under draws e_k the road's covariance is M (E'E / K) M' (the
    Newton steps use the cloud's covariance, here 40 000 draws of the exact one), and the
    widened cloud's covariance is C plus it (within 3 %), its mean m."""
    rng = np.random.default_rng(2)
    target, road, errors = _linear_case(rng, prior_std)
    a, g, p = target.a, target.g, target.a.shape[1]
    p0 = np.zeros((p, p)) if prior_std is None else np.eye(p) / prior_std**2
    cov = np.linalg.inv(eta * a.T @ a + p0)
    mean = cov @ (eta * a.T @ target.observed[:, 0])
    z = rng.multivariate_normal(mean, cov, size=40_000)
    spread = road_spread(target, road, errors, z, eta, np.random.default_rng(4))
    m = cov @ (eta * a.T @ g)
    e = errors.reshape(32, -1)
    # two chord-Newton steps with the cloud's sample covariance: exact to (1 % sampling)^2
    assert np.allclose(spread.shifts, -(m @ e.T).T, rtol=1e-3,
                       atol=1e-3 * np.abs(m @ e.T).max())
    ref = m @ (e.T @ e / 32) @ m.T
    assert np.allclose(spread.covariance, ref, rtol=0.05, atol=0.02 * np.abs(ref).max())
    widened = np.cov(spread.z, rowvar=False)
    assert np.allclose(widened, cov + ref, rtol=0.03, atol=0.03 * np.abs(cov + ref).max())
    assert np.allclose(spread.z.mean(axis=0), mean, atol=0.02 * np.sqrt(np.diag(cov + ref)))
    assert spread.outside == 0.0


def test_the_widened_cloud_is_cut_to_the_priors_bounds():
    """Reference: the truncated normal (scipy.stats.truncnorm). With a flat prior bounded
    above, the posterior marginalised over the road's error is N(m, C + C_e) cut at the
    bound; the first parameter's bound sits 3 std above its mean given the road (the cloud
    barely touches it) and 1.2 std of the widened spread. The widened cloud's mean and
    std of that parameter match the truncated normal's within 2 %, every draw is inside,
    and the fraction left out is the normal's mass beyond the bound."""
    from scipy.stats import norm, truncnorm

    rng = np.random.default_rng(8)
    target, road, errors = _linear_case(rng)
    a, g = target.a, target.g
    cov = np.linalg.inv(a.T @ a)
    mean = cov @ (a.T @ target.observed[:, 0])
    m = cov @ a.T @ g
    e = errors.reshape(32, -1)
    total = np.sqrt(cov[0, 0] + (m @ (e.T @ e / 32) @ m.T)[0, 0])
    bound = mean[0] + 3.0 * np.sqrt(cov[0, 0])
    upper = np.full(3, 1e3)
    upper[0] = bound
    priors = PriorSet(parameters=tuple(
        ParameterPrior(name=f"t{i}", lower=-1e3, upper=float(upper[i])) for i in range(3)))
    target = LinearTarget(a, g, target.observed, priors)
    z = rng.multivariate_normal(mean, cov, size=200_000)
    z = z[z[:, 0] <= bound][:40_000]
    spread = road_spread(target, road, errors, z, 1.0, np.random.default_rng(5))
    ref = truncnorm((-1e3 - mean[0]) / total, (bound - mean[0]) / total, loc=mean[0],
                    scale=total)
    assert np.all(spread.z[:, 0] <= bound)
    assert spread.z[:, 0].mean() == pytest.approx(ref.mean(), abs=0.02 * total)
    assert spread.z[:, 0].std() == pytest.approx(ref.std(), rel=0.02)
    assert spread.outside == pytest.approx(norm.sf((bound - mean[0]) / total), abs=0.01)


#: the multiple-imputation check: an acceptance case, its run, and the imputations
MI_CASE, MI_RUN, MI_DRAWS = "model1_seed3", 3, 16


def _identify_on(k: int, survey_error: str = "ignore"):
    """The MI_CASE run identified on the road estimate plus its error draw k (k < 0: on
    the estimate itself), its mean and std; the truth's bridge as in the acceptance tests,
    with the model file's damping ratio for every mode (see the test)."""
    import json

    import fe_update.identify.workbook_runs as wr
    from fe_update.examples.field_test import true_model
    from fe_update.identify.options import IdentifyOptions
    from fe_update.model import load_model

    truth = json.loads((DATA / f"{MI_CASE}.truth.json").read_text())
    model = true_model(load_model(DATA.parents[2] / "models" / "example_bridge.toml"),
                       truth["bridge_changes"])
    wb = read_workbook(DATA / f"{MI_CASE}.xlsx")
    surveyed = wr.surveyed_road

    def imputed(*args, **kwargs):
        road, est = surveyed(*args, **kwargs)
        e = est.error_draws(MI_DRAWS, np.random.default_rng(1234))[k]
        return RoadProfile(road.x_m, road.elevation_m + e[None]), est

    wr.surveyed_road = imputed if k >= 0 else surveyed
    try:
        res = wr.identify_workbook_run(wb, model, wb.runs[MI_RUN].run_id,
                                       IdentifyOptions(survey_error=survey_error,
                                                       bridge_damping="model"),
                                       seed=MI_RUN)
    finally:
        wr.surveyed_road = surveyed
    return res.names, res.mean, res.std, res.road_json()


@pytest.mark.slow
def test_the_carried_error_matches_multiple_imputation():
    """Reference: multiple imputation (Rubin 1987). The run is identified again under 16
    draws of the road given the survey (estimate + error draw, each a whole tempered SMC
    with the survey's error ignored); the total variance, the mean within-draw variance plus
    (1 + 1/K) x the variance of the means between draws, is the posterior marginalised over
    the road's error. The default's std (the error carried in to first order) is within
    0.7-1.4 x its root for every parameter (measured: 0.79-1.23 on seed 3's run R4, where
    the error widens the conditional std by up to 2.8 x); the conditional std alone is
    below 0.7 x for some. The JSON gives both stds. The bridge keeps the model file's
    damping ratio: there the survey's error matters most on this run, so the check tells the
    carried error from none. (With the measured damping law, the default, the road's share
    of this run's posterior is smaller: measured, the carried std 0.87-1.35 x the MI
    reference's, the conditional 0.70-1.27 x.)"""
    from joblib import Parallel, delayed

    runs = Parallel(n_jobs=2)(delayed(_identify_on)(k) for k in range(MI_DRAWS))
    names, _, std, doc = _identify_on(-1, "propagate")
    _, _, given, _ = _identify_on(-1, "ignore")
    # the same sampler path (the road's draws have their own stream): the JSON's
    # std_given_road is the ignoring run's std
    assert np.allclose([doc["std_given_road"][n] for n in names], given, rtol=1e-12)
    means = np.array([r[1] for r in runs])
    within = np.mean(np.array([r[2] for r in runs]) ** 2, axis=0)
    total = np.sqrt(within + (1 + 1 / MI_DRAWS) * means.var(axis=0, ddof=1))
    ratio = std / total
    assert np.all((ratio > 0.7) & (ratio < 1.4)), dict(zip(names, np.round(ratio, 2)))
    assert np.min(given / total) < 0.7


def test_the_report_says_how_much_the_survey_error_widened_and_moved():
    """survey_error_sentence: the std factors' range and the largest, from clouds whose
    spreads are known (1 and 2 x); the bounds clause only when draws were left out; the
    fallback when no draw could be simulated."""
    from fe_update.identify.road_uncertainty import survey_error_sentence

    rng = np.random.default_rng(0)
    given = rng.standard_normal((4000, 2))
    widened = given * np.array([1.0, 2.0]) + np.array([0.0, 0.5])
    reported = (("front_tyre_N_m", "identified"), ("rear_tyre_N_m", "identified"))
    text = survey_error_sentence(given, widened, reported, 32)
    assert "32 draws" in text and "by 1.00-2.00 x (most: rear_tyre_N_m)" in text
    assert "bounds" not in text
    cut = survey_error_sentence(given, widened, reported, 32, outside=0.12)
    assert "12 % of the widened cloud" in cut and "rear_tyre_N_m by 0.25 std" in cut
    assert "not carried" in survey_error_sentence(given, widened, reported, 0)
