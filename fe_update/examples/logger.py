"""The data logger of the independent test-data generator (not the identifier's model of it).

A delta-sigma logger samples far above the output rate and decimates with a linear-phase FIR
low-pass whose group delay it compensates, so the record has no phase lag and no content
above about 0.45 fs (e.g. HBM QuantumX, NI 9234 data sheets). Here: the simulated signal at
``rate_factor * fs`` is filtered by a Kaiser-window FIR (``scipy.signal.firwin``; cut-off
0.45 fs, 90 dB stop band, ``numtaps`` from Kaiser's formula), delay-compensated (applied
centred), sampled every ``rate_factor``-th value, then Gaussian sensor noise of a stated
fraction of each channel's RMS (over a stated window) is added. The identifier's default
measurement model is an 8-pole Butterworth at 0.4 fs: a different filter on purpose.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

#: FIR cut-off as a fraction of the output rate, stop-band attenuation (dB), transition
#: width as a fraction of the output rate
CUTOFF_FRACTION = 0.45
STOPBAND_DB = 90.0
TRANSITION_FRACTION = 0.1


def decimation_filter(rate_factor: int) -> np.ndarray:
    """FIR taps (odd count) at the fast rate; frequencies in units of the OUTPUT rate."""
    fast = float(rate_factor)
    numtaps, beta = signal.kaiserord(STOPBAND_DB, TRANSITION_FRACTION / (0.5 * fast))
    numtaps += 1 - numtaps % 2
    return signal.firwin(numtaps, CUTOFF_FRACTION, window=("kaiser", beta), fs=fast)


def log_signal(fast_signal: np.ndarray, rate_factor: int) -> np.ndarray:
    """Filter (n_fast, n_ch) at the fast rate with the delay-compensated FIR and keep every
    ``rate_factor``-th sample (the first one included): (ceil(n_fast / r), n_ch)."""
    taps = decimation_filter(rate_factor)
    half = taps.size // 2
    padded = np.pad(fast_signal, ((half, half), (0, 0)))
    filtered = signal.fftconvolve(padded, taps[:, None], mode="valid", axes=0)
    return filtered[::rate_factor]


def add_noise(record: np.ndarray, noise_ratio: float, window: slice,
              rng: np.random.Generator) -> np.ndarray:
    """record (n, n_ch) + white Gaussian noise of std ``noise_ratio`` x each channel's RMS
    over ``window`` (the samples with the truck on the bridge)."""
    rms = np.sqrt(np.mean(record[window] ** 2, axis=0))
    return record + noise_ratio * rms * rng.standard_normal(record.shape)
