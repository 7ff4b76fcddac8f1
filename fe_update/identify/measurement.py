"""The measurement model: what a data logger does to the bridge's accelerations (issue 11,
item 1), applied to the prediction, and the analysis band applied to record and prediction.

1. The passage is simulated at ``oversampling`` (>= 8) x fs.
2. Logger anti-alias filter (prediction only: the record went through the real one): by
   default an 8-pole Butterworth low-pass at 0.4 fs applied forward and backward (zero
   phase, ``scipy.signal.sosfiltfilt``; the magnitude is squared, -6 dB at the cut-off).
   It is applied as the filter's two-sided impulse response (computed once with
   ``sosfiltfilt`` on a unit impulse, truncated where it falls below 1e-7 of its peak) and
   evaluated directly at the record's sample times, which are in general not on the
   simulation grid (entry time off the grid): the kernel is shifted by that fraction of a
   step (cubic interpolation of the kernel). The bridge is at rest before the entry, so the
   prediction is exactly zero there.
3. Optional analysis band ``[highpass_hz, lowpass_hz]`` (workbook ``test_info`` keys
   ``highpass_hz`` / ``lowpass_hz`` or the command line): a 4-pole Butterworth band-, high- or
   low-pass, zero phase, applied to the record and to the prediction over the SAME window of
   samples (from ``pre_s`` before the entry to the end of the fitted window plus the
   run-out), so both see the same edges.

The VBI keeps every FE mode up to ``mode_cutoff_factor`` (1.5) x the cut-off (the lower of
the anti-alias cut-off and ``lowpass_hz``). The modes above are not negligible below the
cut-off: a moving load's influence line has short features that they make, and on the
acceptance records (README, issue 11) 3 x instead of 1.5 x took the worst sensor's 0.2-2 Hz
residual at the true truck from 85 % to 38 % (4 x: no further change), at +3 s per
identification; 1.5 x is kept as the default because 3 x did not improve the identified
parameters there.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator
from scipy import signal
from scipy.interpolate import CubicSpline

from fe_update.conventions import ANTIALIAS_FRACTION

#: record samples per block of the anti-alias product (see MeasurementChain.sample)
GROUP = 32


class MeasurementOptions(BaseModel):
    """The chain's settings (ranges declared here; see the module docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    oversampling: int = Field(default=8, ge=8, le=32)
    antialias_fraction: float = Field(default=ANTIALIAS_FRACTION, gt=0.05, lt=0.5)
    antialias_order: int = Field(default=8, ge=2, le=12)
    highpass_hz: float | None = Field(default=None, gt=0.0)
    lowpass_hz: float | None = Field(default=None, gt=0.0)
    band_order: int = Field(default=4, ge=1, le=8)
    mode_cutoff_factor: float = Field(default=1.5, ge=1.0, le=4.0)

    @model_validator(mode="after")
    def _band(self) -> MeasurementOptions:
        lo, hi = self.highpass_hz, self.lowpass_hz
        if lo is not None and hi is not None and not lo < hi:
            raise ValueError(f"highpass_hz = {lo} must be below lowpass_hz = {hi}")
        return self

    def cutoff_hz(self, fs_hz: float) -> float:
        """The upper edge of what the record holds: the anti-alias cut-off or lowpass_hz."""
        aa = self.antialias_fraction * fs_hz
        return min(aa, self.lowpass_hz) if self.lowpass_hz else aa

    def max_mode_hz(self, fs_hz: float) -> float:
        """Highest FE mode frequency kept in the VBI."""
        return self.mode_cutoff_factor * self.cutoff_hz(fs_hz)


def zero_phase_kernel(sos: np.ndarray, tol: float = 1e-7) -> np.ndarray:
    """Two-sided impulse response (2 h + 1,) of ``sosfiltfilt(sos, .)``, centred, cut where
    |h| < tol max|h| on both sides (it sums to the filter's DC gain)."""
    n = 1
    while True:
        n *= 2
        x = np.zeros(2 * n + 1)
        x[n] = 1.0
        h = signal.sosfiltfilt(sos, x, padtype=None)
        big = np.flatnonzero(np.abs(h) >= tol * np.abs(h).max())
        half = max(n - big[0], big[-1] - n)
        if half < n // 2:
            return h[n - half:n + half + 1]


@dataclass(frozen=True)
class MeasurementChain:
    """The chain for one record: fs_hz; options; kernel (2 h + 1,) of the anti-alias filter
    at the simulation rate, already shifted by the record's sub-step offset; band (sos) or
    None."""

    fs_hz: float
    options: MeasurementOptions
    kernel: np.ndarray
    band: np.ndarray | None

    @property
    def half_width(self) -> int:
        return (self.kernel.size - 1) // 2

    def sample(self, fast: np.ndarray, first: int, n_obs: int) -> np.ndarray:
        """Filtered prediction at the record samples: fast (b, n_fast, s) on the simulation
        grid (level j), record sample i sits ``offset`` after level ``first + r i`` (the offset
        is folded into the kernel). Levels outside the array count as zero (the bridge at
        rest before the entry; the caller simulates far enough after the window). Returns
        (b, n_obs, s).

        Computed as one matrix product per group of G consecutive outputs: their inputs are
        a window of r (G - 1) + 2 h + 1 levels and the map from window to outputs is the
        same Toeplitz block for every group (level-3 BLAS instead of a strided sum). The
        products run on the levels-first layout (n_fast, s, b) in which the particle batch
        computes ``fast`` (it hands it over seen batch first), so neither side copies the
        whole simulation; the result is likewise a batch-first view."""
        r, h = self.options.oversampling, self.half_width
        g = GROUP
        n_groups = -(-n_obs // g)
        block_t = self._block_t  # (g, width)
        width = block_t.shape[1]
        n_b, n_fast, n_s = fast.shape
        levels_first = np.moveaxis(fast, 0, -1).reshape(n_fast, n_s * n_b)
        y = np.empty((n_groups * g, n_s * n_b))
        for k in range(n_groups):
            lo = first - h + r * g * k
            y[k * g:(k + 1) * g] = block_t @ _window(levels_first, lo, width)
        return np.moveaxis(y[:n_obs].reshape(n_obs, n_s, n_b), -1, 0)

    @cached_property
    def _block_t(self) -> np.ndarray:
        """(GROUP, width) Toeplitz block, width = r (GROUP - 1) + 2 h + 1: row i holds the
        reversed kernel at columns r i ... (built once per chain)."""
        r, k = self.options.oversampling, self.kernel[::-1]
        block = np.zeros((GROUP, r * (GROUP - 1) + k.size))
        for i in range(GROUP):
            block[i, r * i:r * i + k.size] = k
        return block

    def band_filter(self, x: np.ndarray, axis: int = -2) -> np.ndarray:
        """The analysis band (zero phase) along the time axis, or x unchanged."""
        if self.band is None:
            return x
        return signal.sosfiltfilt(self.band, x, axis=axis)


def _window(x: np.ndarray, lo: int, width: int) -> np.ndarray:
    """Rows lo .. lo + width - 1 of x (n, m), rows outside x as zeros (a view inside)."""
    if lo >= 0 and lo + width <= x.shape[0]:
        return x[lo:lo + width]
    out = np.zeros((width, x.shape[1]))
    a, b = max(lo, 0), min(lo + width, x.shape[0])
    if b > a:
        out[a - lo:b - lo] = x[a:b]
    return out


def measurement_chain(fs_hz: float, offset_s: float, options: MeasurementOptions
                      ) -> MeasurementChain:
    """The chain of a record at fs_hz whose samples lie ``offset_s`` (0 <= offset < the simulation step)
    after a simulation level."""
    r = options.oversampling
    fast = fs_hz * r
    sos = signal.butter(options.antialias_order, options.antialias_fraction * fs_hz,
                        fs=fast, output="sos")
    k = zero_phase_kernel(sos)
    h = (k.size - 1) // 2
    lags = np.arange(-h, h + 1, dtype=float)
    # y(t_j + offset) = sum_m k(m) x_{j - m} evaluated at a fractional lag: k(m + offset / dt)
    shifted = CubicSpline(lags, k, bc_type="clamped")(lags + offset_s * fast,
                                                      extrapolate=False)
    kernel = np.nan_to_num(shifted)
    band = _band_sos(fs_hz, options)
    return MeasurementChain(fs_hz, options, kernel, band)


def _band_sos(fs_hz: float, options: MeasurementOptions):
    lo, hi = options.highpass_hz, options.lowpass_hz
    if lo is None and hi is None:
        return None
    nyq = 0.5 * fs_hz
    if (hi is not None and hi >= nyq) or (lo is not None and lo >= nyq):
        raise ValueError(f"band [{lo}, {hi}] Hz must lie below the record's Nyquist {nyq:g} Hz")
    if lo is not None and hi is not None:
        return signal.butter(options.band_order, [lo, hi], btype="bandpass", fs=fs_hz,
                             output="sos")
    if lo is not None:
        return signal.butter(options.band_order, lo, btype="highpass", fs=fs_hz, output="sos")
    return signal.butter(options.band_order, hi, btype="lowpass", fs=fs_hz, output="sos")
