"""The road under the wheels from a survey (fe_update.identify.survey)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import integrate

from fe_update.identify.road_uncertainty import ROAD_DRAWS
from fe_update.identify.survey import (
    MIN_POINTS,
    filtered_track,
    fit_survey_spectrum,
    hann_patch_gain,
    road_estimate,
)
from fe_update.vbi.profile import iso8608_gd_n0, iso8608_profiles
from fe_update.workbook import Profile, read_workbook

DATA = Path(__file__).resolve().parent / "data"
STEP, SIGMA = 0.1, 0.5e-3  # survey step (m) and error std (m)


@pytest.fixture(scope="module")
def surveys():
    """64 class-B roads of 200 m (ISO 8608 spectral representation) and their surveys
    every 0.1 m with an independent 0.5 mm error."""
    rng = np.random.default_rng(7)
    x = np.arange(0.0, 200.0, STEP)
    roads = iso8608_profiles(x, "B", rng, 64, band=(0.01, 5.0))
    return roads, roads + SIGMA * rng.standard_normal(roads.shape)


def test_hann_patch_gain_is_the_windows_fourier_transform():
    """Reference: the Fourier integral of the raised-cosine window (1 + cos(2 pi s / L)) / L
    over |s| <= L/2, by quadrature; 1/2 at nL = 1, 0 at nL = 2, 1 for point contact."""
    L = 0.25
    for n in (0.3, 1.35, 4.0, 1.0 / L, 6.5):
        ref = integrate.quad(lambda s, n=n: (1 + np.cos(2 * np.pi * s / L)) / L
                             * np.cos(2 * np.pi * n * s), -L / 2, L / 2)[0]
        assert hann_patch_gain(np.array([n]), L)[0] == pytest.approx(ref, abs=1e-9)
    assert hann_patch_gain(np.array([2.0 / L]), L)[0] == pytest.approx(0.0, abs=1e-12)
    assert np.all(hann_patch_gain(np.array([0.5, 3.0]), 0.0) == 1.0)


def test_the_spectral_fit_recovers_the_roughness_and_the_survey_error(surveys):
    """Reference: the generator's ISO 8608 class B (Gd(0.1) = 64e-6 m^3) and its 0.5 mm
    survey error; one 2000-point survey each (measured spread: Gd 7 %, sigma 16 %)."""
    _, surveyed = surveys
    for z in surveyed[:8]:
        fit = fit_survey_spectrum(z, STEP)
        assert fit.iso_class == "B"
        assert fit.gd_n0_m3 == pytest.approx(iso8608_gd_n0("B"), rel=0.2)
        assert fit.error_std_m == pytest.approx(SIGMA, rel=0.25)


def test_the_wiener_estimate_removes_the_attenuation_bias(surveys):
    """Regression calibration (Carroll et al. 2006, ch. 4): the true road regressed on the
    estimate over a band of spatial frequencies has slope 1 for E[r | survey], and slope
    sum S_r / sum (S_r + N) < 1 (the closed form of the attenuation) for the raw survey."""
    roads, surveyed = surveys
    n = np.fft.rfftfreq(roads.shape[1], STEP)
    noise = 2 * SIGMA**2 * STEP
    s_r = iso8608_gd_n0("B") * 0.01 / np.where(n > 0, n, 1.0) ** 2

    def slope(estimates, sel):
        R = np.fft.rfft(roads, axis=1)[:, sel]
        X = np.fft.rfft(estimates, axis=1)[:, sel]
        return np.sum((R * X.conj()).real) / np.sum(np.abs(X) ** 2)

    fitted = np.array([filtered_track(z, STEP, fit_survey_spectrum(z, STEP), 0.0)
                       for z in surveyed])
    for lo, hi in ((0.5, 1.0), (1.0, 2.0), (2.0, 4.0)):
        sel = (n >= lo) & (n <= hi)
        raw_closed = s_r[sel].sum() / (s_r[sel] + noise).sum()
        assert slope(surveyed, sel) == pytest.approx(raw_closed, abs=0.06)
        assert slope(fitted, sel) == pytest.approx(1.0, abs=0.04)
    assert raw_closed < 0.7  # the band where the survey's error matters


def test_a_survey_without_error_is_left_as_it_is(surveys):
    """A noise-free survey: the fitted error is negligible and the estimate equals the
    survey to 0.1 % RMS (reference: the survey itself)."""
    roads, _ = surveys
    fit = fit_survey_spectrum(roads[0], STEP)
    assert fit.error_std_m < 1e-6
    est = filtered_track(roads[0], STEP, fit, 0.0)
    assert np.sqrt(np.mean((est - roads[0]) ** 2)) < 1e-3 * np.std(roads[0])


def test_short_or_uneven_surveys_are_not_wiener_filtered():
    """Fewer than MIN_POINTS points, or uneven chainages: no spectral fit, the report says
    why, and the patch still acts (a 0.25 m raised cosine halves a 0.25 m wave: the
    closed-form gain at nL = 1)."""
    x = np.arange(-2.0, 2.0, 0.005)
    ch = np.linspace(-2.0, 2.0, MIN_POINTS - 1)
    wave = 1e3 * np.sin(2 * np.pi * ch / 0.25)
    prof = Profile(chainage_m=ch, elevation_mm=wave, left_mm=None, right_mm=None)
    est = road_estimate(prof, x, "cubic", 0.25)
    assert est.fits == () and "fewer than" in est.sentence()
    mid = np.abs(x) < 1.5
    assert np.max(np.abs(est.left_m[mid])) == pytest.approx(0.5, rel=0.05)
    uneven = Profile(chainage_m=np.sort(np.r_[np.linspace(-2, 2, 300), 0.013]),
                     elevation_mm=np.zeros(301), left_mm=None, right_mm=None)
    assert "not evenly spaced" in road_estimate(uneven, x, "cubic", 0.0).sentence()


def test_the_acceptance_surveys_are_fitted_with_their_stated_error():
    """The acceptance workbooks' surveys (truth: class A, 0.3 mm every 0.1 m, rounded to
    0.1 mm: 0.3 mm in all): both tracks are fitted and named in the report's sentence."""
    wb = read_workbook(DATA / "model1_seed1.xlsx")
    x = np.arange(-60.0, 100.0, 0.05)
    est = road_estimate(wb.profile, x, "cubic", 0.25)
    assert len(est.fits) == 2
    for fit in est.fits:
        assert fit.iso_class == "A"
        assert fit.error_std_m == pytest.approx(np.hypot(0.3e-3, 0.1e-3 / np.sqrt(12)),
                                                rel=0.2)
    assert "Wiener estimate" in est.sentence() and "class A" in est.sentence()


def test_a_survey_denser_than_the_grid_is_filtered_at_its_own_points():
    """A survey every 0.01 m (finer than the identifier's 0.05 m grid) with a 0.5 mm error,
    through road_estimate: the true road regressed on the estimate on the grid has slope 1
    (regression calibration, as above) up to 4 cycles/m; the raw survey's is below 0.8."""
    rng = np.random.default_rng(11)
    fine = np.arange(0.0, 120.0, 0.01)
    roads = iso8608_profiles(fine, "B", rng, 16, band=(0.01, 10.0))
    grid = np.arange(0.0, 120.0, 0.05)
    on_grid = roads[:, ::5][:, :grid.size]
    n = np.fft.rfftfreq(grid.size, 0.05)
    est, raw = [], []
    for road in roads:
        z = road + SIGMA * rng.standard_normal(road.size)
        prof = Profile(chainage_m=fine, elevation_mm=1e3 * z, left_mm=None, right_mm=None)
        est.append(road_estimate(prof, grid, "linear", 0.0).left_m)
        raw.append(road_estimate(prof, grid, "linear", 0.0, wiener=False).left_m)
    R = np.fft.rfft(on_grid, axis=1)
    for lo, hi in ((1.0, 2.0), (2.0, 4.0)):
        sel = (n >= lo) & (n <= hi)

        def slope(e, sel=sel):
            X = np.fft.rfft(np.array(e), axis=1)[:, sel]
            return np.sum((R[:, sel] * X.conj()).real) / np.sum(np.abs(X) ** 2)

        assert slope(est) == pytest.approx(1.0, abs=0.05)
    assert slope(raw) < 0.8


def test_each_track_is_fitted_to_its_own_survey():
    """A profile with a left track (0.5 mm error) and a centreline (0.2 mm) but no right
    track: the left track's fit finds its own error (reference: the generator's 0.5 mm),
    and the right wheel path, which is the centreline, is filtered with the centreline's."""
    rng = np.random.default_rng(5)
    ch = np.arange(0.0, 150.0, STEP)
    road = iso8608_profiles(ch, "A", rng, 1, band=(0.01, 5.0))[0]
    left = road + SIGMA * rng.standard_normal(ch.size)
    centre = road + 0.2e-3 * rng.standard_normal(ch.size)
    prof = Profile(chainage_m=ch, elevation_mm=1e3 * centre, left_mm=1e3 * left, right_mm=None)
    est = road_estimate(prof, ch, "linear", 0.0)
    assert len(est.fits) == 1
    assert est.fits[0].error_std_m == pytest.approx(SIGMA, rel=0.25)
    for track, survey_, by in ((est.left_m, left, 0.8), (est.right_m, centre, 0.95)):
        assert np.std(track - road) < by * np.std(survey_ - road)  # the error is reduced


def test_a_flat_survey_is_left_flat_with_a_reason():
    """An all-zero survey has no spectrum to fit: no Wiener filter, no exception, the road
    stays flat and the report says why."""
    ch = np.arange(0.0, 50.0, STEP)
    prof = Profile(chainage_m=ch, elevation_mm=np.zeros(ch.size), left_mm=None, right_mm=None)
    est = road_estimate(prof, np.arange(0.0, 50.0, 0.05), "cubic", 0.25)
    assert est.fits == () and "not a road's" in est.sentence()
    assert not np.any(est.left_m) and not np.any(est.right_m)


def test_the_options_reach_the_road_and_the_report(monkeypatch):
    """identify_workbook_run: smc states the road in the report and drives the truck on the
    Wiener estimate, with draws of its error to carry into the posterior; --survey-filter
    none on the survey as surveyed, with no draws (no fit) and a sentence saying so;
    --survey-error ignore with no draws and its sentence; the bootstrap filter gets the
    survey as surveyed under point contact (its road unchanged by this module), no draws and
    no sentence. identify_passage is stubbed: this checks the wiring only."""
    from dataclasses import dataclass, field

    import fe_update.identify.workbook_runs as wr
    from fe_update.identify.options import IdentifyOptions
    from fe_update.vbi.bridge import beam_bridge
    from fe_update.vbi.profile import survey_tracks

    @dataclass(frozen=True)
    class Stub:
        choices: tuple = ()
        extra: dict = field(default_factory=dict)

    roads, errors = [], []

    def fake(bridge, nominal, record, passage, *args, **kwargs):
        roads.append(passage.road)
        errors.append(passage.road_errors)
        return Stub()

    monkeypatch.setattr(wr, "identify_passage", fake)
    wb = read_workbook(DATA / "model1_seed1.xlsx")
    beam = beam_bridge(33.0, 2.0e10, 1.2e4, n_modes=6, damping_ratio=0.02)
    smc = wr.identify_workbook_run(wb, beam, "R1", IdentifyOptions())
    none = wr.identify_workbook_run(wb, beam, "R1", IdentifyOptions(survey_filter="none"))
    boot = wr.identify_workbook_run(wb, beam, "R1", IdentifyOptions(method="bootstrap"))
    ignore = wr.identify_workbook_run(wb, beam, "R1", IdentifyOptions(survey_error="ignore"))
    assert smc.choices[0].startswith("Road: the survey's Wiener estimate")
    assert none.choices[0].startswith("Road: the survey as surveyed (no Wiener filter")
    assert boot.choices == ()
    # the survey's error: drawn for the default, on the road's grid; not without a fit
    assert errors[0].shape == (ROAD_DRAWS, 2, roads[0].x_m.size) and np.std(errors[0]) > 0
    assert errors[1] is None and "no spectral fit" in none.choices[1]
    assert errors[2] is None and errors[3] is None
    assert "--survey-error ignore" in ignore.choices[1]
    raw_left, _ = survey_tracks(wb.profile, roads[2].x_m, "cubic")
    assert np.array_equal(roads[2].elevation_m[0, 0], raw_left)
    assert not np.allclose(roads[0].elevation_m, roads[1].elevation_m)


def test_a_bad_survey_option_is_one_line_naming_its_flag():
    """The options' values are checked where the options are made: one InputError line."""
    from fe_update.errors import InputError
    from fe_update.identify.workbook_runs import identify_options

    with pytest.raises(InputError, match="--survey-filter = 'median'"):
        identify_options(survey_filter="median")
    with pytest.raises(InputError, match="--survey-error = 'drop'"):
        identify_options(survey_error="drop")
