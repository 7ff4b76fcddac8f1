"""The road under the wheels from a surveyed profile: the survey's error removed by a
Wiener estimate, then the tyre's envelopment (issue 11; the acceptance study in the README).

Why not the survey as it is. A survey every ``step`` with an independent error of std sigma
adds white noise of one-sided PSD ``N = 2 sigma^2 step`` to the road. On the acceptance
records (0.3 mm every 0.1 m, N = 1.8e-8 m^3) that is 11 % of class-A roughness's PSD at a
1 m wavelength (a third of its amplitude), in the band of the truck's wheel hop, and equals
it at 0.33 m. A model that is linear in the road and is driven by the
noisy survey fits the record best with a LOWER gain (the attenuation bias of a regressor
with errors, Carroll et al. 2006, ch. 3). Driving it instead by the road's conditional mean
given the survey, ``E[r | survey]``, removes that bias (regression calibration, ibid. ch. 4).
For a Gaussian road of PSD S_r, that mean is the Wiener filter
``H(n) = S_r(n) / (S_r(n) + N)`` (Wiener 1949) applied to the survey.

Both spectra come from the survey itself: its one-sided PSD (Welch, detrended) over
``n >= 0.05`` cycles/m up to its Nyquist is fitted in log by ``S(n) = a n^-2 + N``: ISO 8608's
waviness w = 2 (``Gd(n0) = a / n0^2``, n0 = 0.1 cycles/m, which names the class) plus the
survey's white error (``sigma = sqrt(N / (2 step))``). A survey without noise gets ``N ~ 0``
and ``H ~ 1``: it is left as it is.

The tyre. A tyre envelops the wavelengths shorter than its contact patch. Its effective road
is a smooth, bell-shaped average of the road under the patch, not a box (the tandem
elliptical cam of Schmeitz, Besselink & Jansen 2007), taken here as a raised cosine
(Hann window) over the contact length L: gain ``P(n) = sinc(n L) / (1 - (n L)^2)``. A box of
the same length (the moving average used before) attenuates 2.5 x as much: at 0.25 m,
P(1.35 cycles/m) = 0.93 against 0.82 for the box (the wheel hop at 40 km/h), whose dynamic
tyre force is then 11 % smaller. H acts on the survey at its own points (where its noise
level is the fitted N), P on the road interpolated from them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from scipy import optimize, signal
from scipy.special import digamma

from fe_update.vbi.profile import ISO8608_CLASSES, ISO8608_N0, iso8608_gd_n0, survey_tracks

if TYPE_CHECKING:
    from fe_update.workbook import Profile

#: fewest survey points for the spectral fit (fewer: the survey is used unfiltered)
MIN_POINTS = 128
#: lowest spatial frequency of the fit (cycles/m): longer waves are camber and settlement
FIT_FROM_CYCLES_M = 0.05
#: a road's roughness exceeds a survey's noise at this spatial frequency (2 m waves)
PLAUSIBLE_CYCLES_M = 0.5
#: relative spread of the survey's steps still taken as evenly spaced (rounded chainages)
EVEN_STEPS = 0.01


@dataclass(frozen=True)
class SurveyFit:
    """One track's fitted spectrum: ``roughness_m3`` = a (S_r = a n^-2, m^3 with n in
    cycles/m), ``noise_m3`` = N (one-sided white PSD of the survey error), ``step_m``."""

    roughness_m3: float
    noise_m3: float
    step_m: float

    @property
    def gd_n0_m3(self) -> float:
        """ISO 8608 Gd(n0 = 0.1 cycles/m) (m^3)."""
        return self.roughness_m3 / ISO8608_N0**2

    @property
    def iso_class(self) -> str:
        """The ISO 8608 class whose geometric-mean Gd(n0) is nearest in log."""
        k = np.log(self.gd_n0_m3 / iso8608_gd_n0("A")) / np.log(4.0)
        return ISO8608_CLASSES[int(np.clip(np.round(k), 0, len(ISO8608_CLASSES) - 1))]

    @property
    def error_std_m(self) -> float:
        """The survey's error std (m): N = 2 sigma^2 step."""
        return float(np.sqrt(self.noise_m3 / (2.0 * self.step_m)))

    def _roughness(self, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(S_r = a n^-2 (m^3) with 1 at n = 0, the mask n > 0)."""
        n = np.asarray(n, float)
        positive = n > 0
        return self.roughness_m3 / np.where(positive, n, 1.0) ** 2, positive

    def wiener_gain(self, n: np.ndarray) -> np.ndarray:
        """H(n) = S_r / (S_r + N) at spatial frequencies n (cycles/m); 1 at n = 0."""
        s_r, positive = self._roughness(n)
        return np.where(positive, s_r / (s_r + self.noise_m3), 1.0)

    def error_psd(self, n: np.ndarray) -> np.ndarray:
        """One-sided PSD (m^3) of the road's error left by the Wiener estimate, r - H survey:
        S_r N / (S_r + N) (Wiener 1949): the survey's noise N where the road dominates, the
        road's own S_r where the noise does; N at n = 0."""
        s_r, positive = self._roughness(n)
        return np.where(positive, s_r * self.noise_m3 / (s_r + self.noise_m3), self.noise_m3)


def hann_patch_gain(n: np.ndarray, contact_length_m: float) -> np.ndarray:
    """Gain (n,) of a raised-cosine tyre patch of length L at n cycles/m (the Fourier
    transform of ``(1 + cos(2 pi s / L)) / L`` on |s| <= L/2): sinc(nL) / (1 - (nL)^2),
    1/2 at nL = 1. L = 0 is point contact (gain 1)."""
    u = np.abs(np.asarray(n, float)) * contact_length_m
    near = np.isclose(u, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.sinc(u) / (1.0 - u**2)
    return np.where(near, 0.5, g)


def fit_survey_spectrum(z_m: np.ndarray, step_m: float) -> SurveyFit | None:
    """Fit S(n) = a n^-2 + N to the one-sided PSD of a uniformly sampled track z_m (n_z,)
    m (module docstring); least squares in log over FIT_FROM_CYCLES_M..Nyquist. None when
    the spectrum is not a road's: too few positive bins (a flat survey), or roughness below
    the survey's noise already at 2 m wavelengths (the fit would then filter the road away).

    The log of a Welch estimate averaging K segments is biased by psi(K) - log K (a chi^2
    of 2K degrees of freedom; Hann-windowed, half-overlapping segments have slightly fewer,
    so this is the correction's leading part): the model's log is shifted by it."""
    z = np.asarray(z_m, float)
    nperseg = int(min(256, max(z.size // 4, 16)))
    f, p = signal.welch(signal.detrend(z), fs=1.0 / step_m, nperseg=nperseg)
    keep = (f >= FIT_FROM_CYCLES_M) & (p > 0)
    if np.count_nonzero(keep) < 4:
        return None
    f, p = f[keep], p[keep]
    segments = 1 + (z.size - nperseg) // (nperseg // 2)
    shift = digamma(segments) - np.log(segments)

    def log_misfit(q):
        return np.log(np.exp(q[0]) / f**2 + np.exp(q[1])) + shift - np.log(p)

    start = [np.log(np.median(p * f**2)), np.log(np.min(p))]
    q = optimize.least_squares(log_misfit, start).x
    fit = SurveyFit(float(np.exp(q[0])), float(np.exp(q[1])), float(step_m))
    return fit if fit.roughness_m3 / PLAUSIBLE_CYCLES_M**2 > fit.noise_m3 else None


def stationary_draws(psd, n_points: int, step_m: float, n_draws: int,
                     rng: np.random.Generator) -> np.ndarray:
    """(n_draws, n_points) zero-mean Gaussian sequences at step_m with the one-sided PSD
    ``psd(n)`` (m^3, n cycles/m): white noise coloured in the frequency domain over twice the
    length, of which the first half is kept (no wrap-around correlation)."""
    m = 2 * int(n_points)
    n = np.fft.rfftfreq(m, step_m)
    gain = np.sqrt(psd(n) / (2.0 * step_m))
    white = rng.standard_normal((int(n_draws), m))
    return np.fft.irfft(np.fft.rfft(white, axis=1) * gain, m, axis=1)[:, :n_points]


def filtered_track(z_m: np.ndarray, step_m: float, fit: SurveyFit | None,
                   contact_length_m: float) -> np.ndarray:
    """The track z_m (n_z,) m through H(n) P(n) (no H when fit is None), by FFT of its even
    extension (no wrap-around jump at the ends)."""
    z = np.asarray(z_m, float)
    if fit is None and contact_length_m <= 0:
        return z
    ext = np.concatenate([z, z[::-1]])
    n = np.fft.rfftfreq(ext.size, step_m)
    gain = hann_patch_gain(n, contact_length_m)
    if fit is not None:
        gain = gain * fit.wiener_gain(n)
    return np.fft.irfft(np.fft.rfft(ext) * gain, ext.size)[: z.size]


@dataclass(frozen=True)
class RoadEstimate:
    """The two wheel tracks the wheels see, left_m and right_m (n_x,) m on the grid x_m, and
    how they were made: ``column_fits`` (profile column -> SurveyFit, empty when no Wiener
    filter), ``contact_length_m``, ``reason`` (why no Wiener filter, or ""), and the
    ``survey`` (the workbook Profile) and ``interpolation`` from which :meth:`error_draws`
    draws what the estimate leaves out."""

    x_m: np.ndarray
    left_m: np.ndarray
    right_m: np.ndarray
    column_fits: dict
    contact_length_m: float
    reason: str = ""
    survey: Profile | None = None
    interpolation: str = "cubic"

    @property
    def fits(self) -> tuple[SurveyFit, ...]:
        """The wheel tracks' fits, or the centreline's when the survey has no tracks."""
        tracks = tuple(self.column_fits[k] for k in _TRACKS if k in self.column_fits)
        return tracks or tuple(self.column_fits.values())

    def sentence(self) -> str:
        patch = (f"under a raised-cosine tyre patch of {self.contact_length_m:g} m"
                 if self.contact_length_m > 0 else "under point contact")
        if not self.fits:
            return f"Road: the survey as surveyed{self.reason}, {patch}."
        gd = " / ".join(f"{f.gd_n0_m3:.3g}" for f in self.fits)
        err = " / ".join(f"{f.error_std_m * 1e3:.2f}" for f in self.fits)
        return (f"Road: the survey's Wiener estimate E[road | survey] (fitted to the survey: "
                f"roughness Gd(0.1) = {gd} m^3, ISO 8608 class {self.fits[0].iso_class}; "
                f"survey error {err} mm every {self.fits[0].step_m:g} m), {patch}.")

    def error_draws(self, n_draws: int, rng: np.random.Generator) -> np.ndarray | None:
        """(n_draws, 2, n_x) m: draws of the road's error r - estimate on the grid, left and
        right track (None without a Wiener estimate). Each surveyed column's error is drawn
        at the survey points with :meth:`SurveyFit.error_psd`, independently of the others,
        then interpolated and put under the tyre patch as the estimate was: the conditional
        law of the road given the survey, about its mean (a Gaussian road). Independent:
        the survey's noise is each track's own; the other part, (1 - H) r, carries the
        tracks' coherence, but only at short waves where H < 1 and the tracks' roughness is
        least coherent."""
        if not self.column_fits:
            return None
        ch = np.asarray(self.survey.chainage_m, float)
        step = self.fits[0].step_m
        draws = {k: 1e3 * stationary_draws(f.error_psd, ch.size, step, n_draws, rng)
                 for k, f in self.column_fits.items()}
        return np.stack([
            under_the_wheels(replace(self.survey, **{k: d[i] for k, d in draws.items()}),
                             self.x_m, self.interpolation, self.contact_length_m)
            for i in range(int(n_draws))])


def _survey_step(chainage_m: np.ndarray) -> tuple[float, str]:
    """The survey's step (m) and "" when it is evenly spaced (within EVEN_STEPS) with enough
    points for the spectral fit; else 0 and why not."""
    steps = np.diff(chainage_m)
    if chainage_m.size < MIN_POINTS:
        return 0.0, f" (fewer than {MIN_POINTS} points for a spectral fit)"
    step = float(np.median(steps))
    if np.ptp(steps) > EVEN_STEPS * step:
        return 0.0, " (its chainages are not evenly spaced)"
    return step, ""


#: the profile's tracks: where each wheel track's survey is, with the centreline's as fallback
_TRACKS = ("left_mm", "right_mm")


def _column_fits(profile) -> tuple[float, dict, str]:
    """(step, fits, reason): the survey's step and, per surveyed column of the workbook
    Profile (the centreline and each wheel track given), its spectral fit; no fits and why
    when the survey is too short or uneven or a column's spectrum is not a road's."""
    step, reason = _survey_step(np.asarray(profile.chainage_m, float))
    if reason:
        return step, {}, reason
    columns = [k for k in ("elevation_mm",) + _TRACKS if getattr(profile, k) is not None]
    fits = {k: fit_survey_spectrum(1e-3 * np.asarray(getattr(profile, k), float), step)
            for k in columns}
    if any(f is None for f in fits.values()):
        return step, {}, " (its spectrum is not a road's: flat, or noise above roughness)"
    return step, fits, ""


def wiener_profile(profile, wiener: bool = True):
    """(profile, fits, reason): the workbook Profile with each surveyed column (the
    centreline and each wheel track given) replaced by its Wiener estimate at the survey
    points, each fitted to its own survey (module docstring), and the fits (column ->
    SurveyFit); the profile unchanged, no fits and why, when it cannot be."""
    if not wiener:
        return profile, {}, " (no Wiener filter asked for)"
    step, fits, reason = _column_fits(profile)
    if reason:
        return profile, {}, reason
    new = {k: 1e3 * filtered_track(1e-3 * np.asarray(getattr(profile, k), float), step, f, 0.0)
           for k, f in fits.items()}
    return replace(profile, **new), fits, ""


def road_estimate(profile, x_m: np.ndarray, interpolation: str, contact_length_m: float,
                  wiener: bool = True) -> RoadEstimate:
    """The wheel tracks on the uniform grid x_m (n_x,) m from a workbook Profile (chainage_m,
    elevation_mm, optional left_mm / right_mm): the survey's Wiener estimate at its own points
    (:func:`wiener_profile`; filtering there, not on the finer grid, keeps the noise level N
    the fit found), then :func:`under_the_wheels`."""
    x = np.asarray(x_m, float)
    estimate, fits, reason = wiener_profile(profile, wiener)
    left, right = under_the_wheels(estimate, x, interpolation, contact_length_m)
    return RoadEstimate(x, left, right, fits, contact_length_m, reason, profile, interpolation)


def under_the_wheels(profile, x_m: np.ndarray, interpolation: str,
                     contact_length_m: float) -> np.ndarray:
    """(2, n_x) m, the left and right tracks of a workbook Profile as the wheels see them on
    the uniform grid x_m (n_x,): interpolated (:func:`fe_update.vbi.profile.survey_tracks`),
    then under the tyre patch P(n). The road estimate and the draws of its error go through
    this one path, so the error is carried exactly as the estimate is made."""
    dx = float(x_m[1] - x_m[0])
    return np.stack([filtered_track(t, dx, None, contact_length_m)
                     for t in survey_tracks(profile, x_m, interpolation)])
