"""Records OMA cannot analyse, and the work of an SSI-cov run (:mod:`fe_update.budget`).

A channel without signal (constant, all zero, or at a scale no accelerometer records) or a
channel whose energy is one spike makes the output covariance singular: pyOMA2 then fails
with ``LinAlgError: Singular matrix`` or "SVD did not converge", or reports nothing. These
records are refused first with one line naming the sheet and the sensor.

Thresholds: an RMS (about the mean) of a channel between :data:`MIN_RMS_M_S2` (0.1 µg, below
the noise floor of any accelerometer) and :data:`MAX_RMS_M_S2` (10 000 g); no channel with
more than :data:`SPIKE_ENERGY` of its energy in :data:`SPIKE_FRACTION` of its samples.

SSI-cov memory (pyOMA2 ``build_hank``, method "cov"): the future and past output blocks
Y+ and Y- are each (block_rows · n_channels, N) floats, assembled by ``np.vstack`` of as many
slices (2 × during the assembly), so 32 · block_rows · n_channels · N bytes, N the samples
after decimation.
"""

from __future__ import annotations

import numpy as np

from fe_update.budget import FLOAT, Estimate

#: below this RMS (m/s2) a channel holds no signal
MIN_RMS_M_S2 = 1e-9
#: above this RMS (m/s2) a channel is not an acceleration record (wrong units?)
MAX_RMS_M_S2 = 1e5
#: a channel is a spike when this fraction of its energy ...
SPIKE_ENERGY = 0.99
#: ... lies in this fraction of its samples (at least one sample)
SPIKE_FRACTION = 1e-3


def signal_problem(data: np.ndarray, sensor_ids) -> str | None:
    """What makes a record (n_samples, n_sensors) m/s2 unusable for OMA, or None."""
    x = np.asarray(data, float)
    x = x - x.mean(axis=0)
    rms = np.sqrt(np.mean(x * x, axis=0))
    for j, sensor in enumerate(sensor_ids):
        if not MIN_RMS_M_S2 <= rms[j] <= MAX_RMS_M_S2:
            what = "is constant (no signal)" if rms[j] == 0 else \
                f"has an RMS of {rms[j]:.3g} m/s2"
            return (f"sensor {sensor!r} {what}; expected an ambient acceleration between "
                    f"{MIN_RMS_M_S2:g} and {MAX_RMS_M_S2:g} m/s2 RMS (a dead channel or wrong "
                    "units? remove its column or fix the record)")
    n_top = max(1, int(SPIKE_FRACTION * x.shape[0]))
    energy = np.sort(x * x, axis=0)[::-1]
    share = energy[:n_top].sum(axis=0) / energy.sum(axis=0)
    for j, sensor in enumerate(sensor_ids):
        if share[j] > SPIKE_ENERGY:
            return (f"sensor {sensor!r} holds {100 * share[j]:.1f} % of its energy in "
                    f"{n_top} of {x.shape[0]} samples (one spike); expected ambient vibration "
                    "throughout the record")
    return None


def ssi_estimate(what: str, n_samples: int, n_channels: int, block_rows: int) -> Estimate:
    """Memory of pyOMA2's SSI-cov Hankel blocks for ``n_samples`` (after decimation)."""
    memory = 4 * FLOAT * float(block_rows) * n_channels * n_samples
    return Estimate(
        about="ambient",
        what=(f"{what} (SSI-cov of {n_samples:,} samples x {n_channels} channels, "
              f"{block_rows} block rows)"),
        memory_bytes=memory,
        hint="use a shorter ambient record or a lower sampling rate, or give a model "
             "(--model) so that the band, and the decimation, follow its frequencies")
