"""Monte Carlo response statistics and DAF distributions (pure array functions).

Batch axis first everywhere: a set of response histories is ``(n_samples, n_steps,
n_channels)`` where a sample is one random roughness realisation (one VBI batch member).

DAF definition (used by every study and stated in the report):
``DAF_i = max_t,s r_i(t, s) / max_x,s r_static(x, s)`` for sample ``i``, where ``r`` is the
response (deflection positive downward, or sagging bending moment) at the chosen stations
``s`` -- one station gives the station DAF, all stations along the span give the "maximum over
the span" DAF -- and ``r_static`` is the same vehicle's static axle loads crawling over the
bridge (:mod:`fe_update.daf.static`). Maxima are taken in the positive (downward / sagging)
sense, not of the absolute value, because the static response is one-signed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fe_update.errors import ModelError

#: the percentile reported beside mean and standard deviation
DAF_PERCENTILE = 95.0


def _as_3d(histories: np.ndarray, name: str) -> np.ndarray:
    x = np.asarray(histories, dtype=float)
    if x.ndim == 2:
        x = x[:, :, None]
    if x.ndim != 3:
        raise ValueError(f"{name}: shape {x.shape}; expected (n_samples, n_steps[, n_channels])")
    if x.shape[0] < 1 or x.shape[1] < 1:
        raise ValueError(f"{name}: shape {x.shape} has no samples or no time steps")
    if not np.all(np.isfinite(x)):
        raise ModelError(f"{name}: {int(np.sum(~np.isfinite(x)))} of {x.size} values are NaN or "
                         "infinite; the passages did not stay finite: check the bridge and "
                         "vehicle values for a near-zero mass or an extreme stiffness")
    return x


@dataclass(frozen=True)
class EnsembleStatistics:
    """Mean and standard deviation histories over roughness samples.

    ``time_s (n_steps,)``, ``mean``/``std`` ``(n_steps, n_channels)``, ``labels`` one per
    channel (e.g. ``"disp_m_x12.5"``), ``n_samples`` and ``ddof`` used for ``std``.
    """

    time_s: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    labels: tuple[str, ...]
    n_samples: int
    ddof: int


def ensemble_statistics(histories, time_s, labels, ddof: int = 1) -> EnsembleStatistics:
    """Sample mean and standard deviation over axis 0 of ``histories``.

    ``histories``: ``(n_samples, n_steps[, n_channels])``; ``time_s``: ``(n_steps,)``;
    ``labels``: one string per channel. ``ddof=1`` (unbiased sample variance) unless one
    sample is given, in which case the standard deviation is 0 by definition (ddof 0).
    """
    x = _as_3d(histories, "ensemble_statistics histories")
    t = np.asarray(time_s, dtype=float)
    if t.shape != (x.shape[1],):
        raise ValueError(f"ensemble_statistics: time_s shape {t.shape}; expected ({x.shape[1]},)")
    labels = tuple(str(s) for s in labels)
    if len(labels) != x.shape[2]:
        raise ValueError(f"ensemble_statistics: {len(labels)} labels for {x.shape[2]} channels")
    used_ddof = ddof if x.shape[0] > 1 else 0
    # shifted by the first sample (the variance is shift-invariant): identical samples, as on
    # a smooth road, then give exactly 0 instead of rounding noise of the mean
    std = (x - x[:1]).std(axis=0, ddof=used_ddof)
    return EnsembleStatistics(
        time_s=t, mean=x.mean(axis=0), std=std, labels=labels,
        n_samples=int(x.shape[0]), ddof=used_ddof)


def peak_response(histories) -> np.ndarray:
    """Largest positive value over time and channels per sample: ``(n_samples,)``."""
    x = _as_3d(histories, "peak_response histories")
    return x.max(axis=(1, 2))


def daf_samples(dynamic, static_peak: float | np.ndarray) -> np.ndarray:
    """DAF per sample = peak dynamic response / peak static response.

    ``dynamic``: ``(n_samples, n_steps[, n_stations])`` dynamic response at the DAF stations;
    ``static_peak``: scalar, or ``(n_samples,)`` when the static axle loads differ per sample,
    the peak of the static crawl response at the same stations (same units). Returns
    ``(n_samples,)``.
    """
    peak = peak_response(dynamic)
    s = np.broadcast_to(np.asarray(static_peak, dtype=float), peak.shape)
    if np.any(~(s > 0)):
        raise ValueError(f"daf_samples: static peak {static_peak!r} must be > 0 (positive "
                         "deflection / sagging moment); check the station lies on the bridge")
    return peak / s


@dataclass(frozen=True)
class DAFStatistics:
    """Distribution of the DAF over roughness samples.

    ``samples (n_samples,)``; ``mean``; ``std`` (ddof 1, 0 for one sample); ``p95`` (95th
    percentile, numpy's linear interpolation); ``n_samples``.
    """

    samples: np.ndarray
    mean: float
    std: float
    p95: float
    n_samples: int

    @property
    def se(self) -> float:
        """Standard error of the mean, std / sqrt(n_samples)."""
        return self.std / float(np.sqrt(self.n_samples))

    def as_row(self) -> dict[str, float]:
        return {"daf_mean": self.mean, "daf_std": self.std, "daf_se": self.se,
                "daf_p95": self.p95, "n_samples": self.n_samples}


def daf_statistics(samples) -> DAFStatistics:
    """Mean, standard deviation (ddof 1) and 95th percentile of DAF samples ``(n_samples,)``."""
    d = np.asarray(samples, dtype=float).ravel()
    if d.size == 0 or not np.all(np.isfinite(d)):
        raise ModelError(f"DAF samples: {int(np.sum(~np.isfinite(d)))} of {d.size} are NaN or "
                         "infinite (expected at least one, all finite); the passages did not "
                         "stay finite: check the bridge and vehicle values for a near-zero mass "
                         "or an extreme stiffness")
    std = float((d - d[0]).std(ddof=1)) if d.size > 1 else 0.0  # shifted: see above
    return DAFStatistics(samples=d, mean=float(d.mean()), std=std,
                         p95=float(np.percentile(d, DAF_PERCENTILE)), n_samples=int(d.size))


class StreamingEnsemble:
    """Mean and standard deviation histories over samples that arrive in chunks.

    Accumulates, per time step and channel, the sums of ``x - x_0`` and ``(x - x_0)^2``
    shifted by the first sample ``x_0`` (the shifted-data algorithm: the same shift as
    :func:`ensemble_statistics`, so identical samples give a zero std exactly); memory
    ``(n_steps, n_channels)`` whatever the number of samples.
    """

    def __init__(self, time_s, labels, ddof: int = 1):
        self.time_s = np.asarray(time_s, float)
        self.labels = tuple(str(s) for s in labels)
        self.ddof = ddof
        self.n = 0
        self.shift = self.s1 = self.s2 = None

    def add(self, histories) -> None:
        """Add a chunk ``(n_chunk, n_steps[, n_channels])``."""
        x = _as_3d(histories, "StreamingEnsemble.add histories")
        if self.shift is None:
            self.shift = x[0].copy()
            self.s1 = np.zeros_like(self.shift)
            self.s2 = np.zeros_like(self.shift)
        d = x - self.shift
        self.s1 += d.sum(axis=0)
        self.s2 += (d * d).sum(axis=0)
        self.n += x.shape[0]

    def result(self) -> EnsembleStatistics:
        if self.n == 0:
            raise ValueError("StreamingEnsemble: no samples were added")
        used = self.ddof if self.n > 1 else 0
        mean_d = self.s1 / self.n
        var = np.maximum(self.s2 - self.n * mean_d**2, 0.0) / max(self.n - used, 1)
        return EnsembleStatistics(time_s=self.time_s, mean=self.shift + mean_d,
                                  std=np.sqrt(var), labels=self.labels, n_samples=self.n,
                                  ddof=used)


def interpolation_weights(x, at: float) -> np.ndarray:
    """Weights w (n,) with ``w @ y = numpy.interp(at, x, y)`` for increasing x (n,)."""
    x = np.asarray(x, float)
    return np.array([np.interp(at, x, e) for e in np.eye(x.size)])


def trend_with_error(samples, x, a: float, b: float, paired: bool):
    """Relative change (%) of the mean DAF from x = a to x = b and its standard error (%).

    ``samples (n_samples, n_cells)``: per-sample DAF of the cells at the increasing positions
    x (n_cells,) of one grid line (linear interpolation between cells). With common random
    numbers (``paired``) sample i of every cell is the same road, so the per-sample
    interpolated values ``S_a, S_b`` are paired and the delta method gives
    ``se(T) = sd(S_b - R S_a) / (sqrt(n) mean(S_a))``, R = mean(S_b)/mean(S_a); for independent
    cells ``se(T)^2 = sum_j (w_b,j - R w_a,j)^2 var_j / n / mean(S_a)^2``. Returns
    (trend %, se %) or None when a or b lies outside x.
    """
    d = np.asarray(samples, float)
    x = np.asarray(x, float)
    if a < x.min() or b > x.max():
        return None
    wa, wb = interpolation_weights(x, a), interpolation_weights(x, b)
    sa, sb = d @ wa, d @ wb
    ma, mb = sa.mean(), sb.mean()
    R = mb / ma
    n = d.shape[0]
    if n < 2:
        return 100.0 * (R - 1.0), float("nan")
    if paired:
        var = np.var(sb - R * sa, ddof=1) / n
    else:
        var = np.sum((wb - R * wa) ** 2 * np.var(d, axis=0, ddof=1)) / n
    return 100.0 * (R - 1.0), 100.0 * float(np.sqrt(var)) / ma
