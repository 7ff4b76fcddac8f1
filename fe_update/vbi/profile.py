"""Road profile: deterministic mean components plus ISO 8608 random unevenness.

Elevations ``r(x)`` are positive UP (m). Two wheel tracks are kept: index 0 = left track
(y = lane_y + track/2), index 1 = right track (y = lane_y - track/2). A planar vehicle (one
contact per axle) sees the mean of the two tracks.

Mean components (functions of the chainage x, bridge entrance at x = 0):
- pre-camber: a parabola of rise ``h`` over each span, ``r = 4 h s (1 - s)``, s = local x / span;
- approach settlement of depth ``d`` over length ``l`` before the entrance: a full-cosine dip
  ``r = -(d / 2) (1 - cos(2 pi (x + l) / l))`` for ``-l <= x <= 0`` (zero value and slope at
  both ends, deepest at ``x = -l/2``) — smooth, so no artificial impact;
- bumps: ``r = (h / 2) (1 + cos(2 pi (x - x_b) / l))`` for ``|x - x_b| <= l/2``.

Random unevenness, ISO 8608:2016: one-sided displacement PSD
``Gd(n) = Gd(n0) (n / n0)^-w`` with n0 = 0.1 cycles/m, w = 2 and the class geometric-mean
``Gd(n0)`` = 16e-6 m^3 for class A, multiplied by 4 for each further class (B 64e-6, ..., H
262144e-6). Samples by the spectral representation (Shinozuka & Jan 1972)
``r(x) = sum_i sqrt(2 Gd(n_i) dn) cos(2 pi n_i x + phi_i)`` with independent uniform phases and
``n_i = i dn`` in the band; the sum is evaluated exactly by an inverse real FFT on a uniform grid
(period ``N dx`` with ``dn = 1 / (N dx)``).

Tyre-patch smoothing: a moving average over the contact length (Harris et al. 2007-style
"footprint" filter), applied to the full profile.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft

from fe_update.errors import InputError

ISO8608_N0 = 0.1  # cycles/m
ISO8608_WAVINESS = 2.0
ISO8608_CLASSES = "ABCDEFGH"


def iso8608_gd_n0(class_: str) -> float:
    """Geometric-mean Gd(n0) (m^3) of an ISO 8608 class 'A'..'H': 16e-6 * 4^index."""
    c = str(class_).upper()
    if len(c) != 1 or c not in ISO8608_CLASSES:
        raise InputError(f"road.class = {class_!r}: expected one of A, B, C, D, E, F, G, H")
    return 16e-6 * 4.0 ** ISO8608_CLASSES.index(c)


def iso8608_psd(n, class_: str) -> np.ndarray:
    """One-sided displacement PSD Gd(n) (m^3) at spatial frequencies n (cycles/m)."""
    n = np.asarray(n, float)
    return iso8608_gd_n0(class_) * (n / ISO8608_N0) ** (-ISO8608_WAVINESS)


def iso8608_profiles(
    x, class_: str, rng: np.random.Generator, n_samples: int, band=(0.01, 10.0), chunk: int = 64
) -> np.ndarray:
    """ISO 8608 random profiles on a uniform grid x (n_x,) (m): returns (n_samples, n_x) m.

    band : (n_min, n_max) cycles/m; n_max must not exceed the grid Nyquist 1/(2 dx).
    The FFT period is at least 4/n_min and at least the grid length, so the band holds at least
    ``3 * n_max / n_min`` frequencies. Computed in chunks of samples to bound memory.
    """
    x = np.asarray(x, float)
    dx = _uniform_dx(x)
    n_min, n_max = float(band[0]), float(band[1])
    if not (0 < n_min < n_max):
        raise InputError(f"road.band_cycles_m = {band}: expected 0 < n_min < n_max")
    if n_max > 0.5 / dx * (1 + 1e-9):
        raise InputError(
            f"road.band_cycles_m upper = {n_max} cycles/m is above the grid Nyquist "
            f"{0.5 / dx:.4g} (dx = {dx:.4g} m); lower it or refine road.dx_m"
        )
    n_fft = scipy.fft.next_fast_len(max(x.size, int(np.ceil(4.0 / (n_min * dx)))), real=True)
    n_fft += n_fft % 2
    dn = 1.0 / (n_fft * dx)
    idx = np.arange(1, n_fft // 2)
    n_i = idx * dn
    sel = idx[(n_i >= n_min) & (n_i <= n_max)]
    amp = np.sqrt(2.0 * iso8608_psd(sel * dn, class_) * dn)
    out = np.empty((n_samples, x.size))
    for start in range(0, n_samples, chunk):
        m = min(chunk, n_samples - start)
        phase = rng.uniform(0.0, 2.0 * np.pi, size=(m, sel.size))
        coef = np.zeros((m, n_fft // 2 + 1), complex)
        coef[:, sel] = 0.5 * n_fft * amp * np.exp(1j * phase)
        out[start : start + m] = scipy.fft.irfft(coef, n=n_fft, axis=1)[:, : x.size]
    return out


def camber(x, spans_m, rise_m: float) -> np.ndarray:
    """Parabolic pre-camber of rise rise_m (m, up) over each span; zero off the bridge."""
    x = np.asarray(x, float)
    out = np.zeros_like(x)
    start = 0.0
    for span in spans_m:
        s = (x - start) / span
        on = (s >= 0) & (s <= 1)
        out = np.where(on, 4.0 * rise_m * s * (1.0 - s), out)
        start += span
    return out


def settlement(x, depth_m: float, length_m: float) -> np.ndarray:
    """Approach settlement dip of depth_m (m) over length_m (m) ending at the entrance x = 0."""
    x = np.asarray(x, float)
    on = (x >= -length_m) & (x <= 0.0)
    return np.where(on, -0.5 * depth_m * (1.0 - np.cos(2 * np.pi * (x + length_m) / length_m)), 0.0)


def bump(x, position_m: float, height_m: float, length_m: float) -> np.ndarray:
    """Cosine bump of height_m (m) and base length_m (m) centred at position_m."""
    x = np.asarray(x, float)
    u = (x - position_m) / length_m
    return np.where(np.abs(u) <= 0.5, 0.5 * height_m * (1 + np.cos(2 * np.pi * u)), 0.0)


def tyre_smoothing(r: np.ndarray, dx: float, contact_length_m: float) -> np.ndarray:
    """Moving average over the tyre contact length along the last axis of r (..., n_x)."""
    n_win = round(contact_length_m / dx)
    if n_win <= 1:
        return r
    kernel = np.ones(n_win) / n_win
    pad = n_win // 2
    padded = np.concatenate(
        [np.repeat(r[..., :1], pad, -1), r, np.repeat(r[..., -1:], n_win - 1 - pad, -1)], axis=-1
    )
    c = np.cumsum(np.concatenate([np.zeros(r.shape[:-1] + (1,)), padded], -1), axis=-1)
    return (c[..., n_win:] - c[..., :-n_win]) * kernel[0]


def _uniform_dx(x: np.ndarray) -> float:
    if x.ndim != 1 or x.size < 2:
        raise InputError("road grid must be a 1-D array with at least 2 points")
    d = np.diff(x)
    if np.ptp(d) > 1e-9 * max(1.0, abs(d[0])) or d[0] <= 0:
        raise InputError("road grid must be uniform and increasing")
    return float(d[0])


@dataclass(frozen=True)
class RoadProfile:
    """Batched road elevations on a uniform chainage grid.

    x_m : (n_x,) uniform chainage (m), entrance at 0. elevation_m : (n_batch, 2, n_x) upward
    elevations of the left (0) and right (1) track (m). Outside the grid the end values hold.
    """

    x_m: np.ndarray
    elevation_m: np.ndarray

    @property
    def n_batch(self) -> int:
        return int(self.elevation_m.shape[0])

    def elevation(self, track, x) -> np.ndarray:
        """Elevation at chainages x (...) on a track: 0 left, 1 right, 'centre' = their mean.

        Returns (n_batch, ...) m (linear interpolation on the grid).
        """
        if track == "centre":
            table = self.elevation_m.mean(axis=1)
        else:
            table = self.elevation_m[:, int(track)]
        x = np.asarray(x, float)
        dx = self.x_m[1] - self.x_m[0]
        u = np.clip((x - self.x_m[0]) / dx, 0.0, self.x_m.size - 1.0)
        i0 = np.minimum(np.floor(u).astype(int), self.x_m.size - 2)
        f = u - i0
        return table[:, i0] * (1.0 - f) + table[:, i0 + 1] * f

    def take(self, indices) -> RoadProfile:
        """Profiles of the selected batch members (e.g. particle resampling)."""
        return RoadProfile(self.x_m, self.elevation_m[np.asarray(indices)])


def smooth_road(x_start_m: float, x_end_m: float, n_batch: int = 1) -> RoadProfile:
    """A level, smooth road (all zeros) over [x_start, x_end]."""
    x = np.array([x_start_m, x_end_m], float)
    return RoadProfile(x, np.zeros((n_batch, 2, 2)))


def build_road(
    x, mean_m=None, left_m=None, right_m=None, n_batch: int = 1, contact_length_m: float = 0.0
) -> RoadProfile:
    """Assemble a RoadProfile from a mean profile (n_x,) and batched tracks (n_batch, n_x).

    right_m None means the right track equals the left (fully correlated tracks).
    """
    x = np.asarray(x, float)
    dx = _uniform_dx(x)
    base = np.zeros(x.size) if mean_m is None else np.asarray(mean_m, float)
    left = np.zeros((n_batch, x.size)) if left_m is None else np.asarray(left_m, float)
    right = left if right_m is None else np.asarray(right_m, float)
    elev = base[None, None, :] + np.stack([left, right], axis=1)
    if contact_length_m > 0:
        elev = tyre_smoothing(elev, dx, contact_length_m)
    return RoadProfile(x, elev)


def survey_tracks(profile, x, interpolation: str = "linear") -> tuple[np.ndarray, np.ndarray]:
    """Left and right wheel-path elevations (n_x,) m on the grid x from a surveyed profile.

    ``profile`` has ``chainage_m`` (strictly increasing), ``elevation_mm`` (centreline) and
    optional ``left_mm`` / ``right_mm`` (None: the centreline is used); end values hold beyond
    the survey. ``interpolation``: "linear" (chords between survey points) or "cubic" (a cubic
    spline through them, which keeps the slope of a smooth road; see
    :func:`fe_update.identify.workbook_runs.surveyed_road`).
    """
    ch = np.asarray(profile.chainage_m, float)
    x = np.asarray(x, float)

    def track(values_mm):
        v = np.asarray(values_mm, float) * 1e-3
        if interpolation == "linear":
            return np.interp(x, ch, v)
        if interpolation == "cubic":
            from scipy.interpolate import CubicSpline

            return CubicSpline(ch, v)(np.clip(x, ch[0], ch[-1]))
        raise InputError(f"profile interpolation = {interpolation!r}: expected 'linear' or "
                         "'cubic'")

    centre = track(profile.elevation_mm)
    left = track(profile.left_mm) if profile.left_mm is not None else centre
    right = track(profile.right_mm) if profile.right_mm is not None else centre
    return left, right


def measured_road(profile, x, contact_length_m: float = 0.0,
                  interpolation: str = "linear") -> RoadProfile:
    """A measured road (workbook ``profile`` sheet) on the uniform grid x (m), one member."""
    left, right = survey_tracks(profile, x, interpolation)
    return build_road(x, None, left[None], right[None], 1, contact_length_m)
