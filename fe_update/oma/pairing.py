"""Pairing of measured and FE modes by shape (MAC), not by order.

The assignment is the one-to-one matching that maximises the total MAC (Hungarian algorithm,
``scipy.optimize.linear_sum_assignment``); pairs whose MAC is below the threshold are dropped,
so a measured mode with no FE counterpart (or the reverse) is reported unpaired. With a
frequency window only pairs within it are candidates: at a dozen deck sensors the MAC cannot
tell bending 4 from bending 8, and a model worth pairing against is not 25 % off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from fe_update.fe.modal import mac_matrix

#: a measured mode pairs only with FE modes within this relative frequency distance
PAIRING_FREQ_WINDOW = 0.25
#: the least MAC of a pair (default)
MAC_THRESHOLD = 0.8


@dataclass(frozen=True)
class ModePairing:
    """Measured-to-FE mode pairs.

    Attributes:
        pairs: tuple of (measured_index, fe_index, mac), ascending measured index.
        unpaired_measured: tuple of measured indices without a partner.
        unpaired_fe: tuple of FE indices without a partner.
        mac: (n_measured, n_fe) MAC matrix.
        frequency_ratio: (n_pairs,) measured / FE frequency of each pair (NaN if not given).
    """

    pairs: tuple[tuple[int, int, float], ...]
    unpaired_measured: tuple[int, ...]
    unpaired_fe: tuple[int, ...]
    mac: np.ndarray
    frequency_ratio: np.ndarray

    def fe_index_of(self, measured_index: int) -> int:
        """FE mode paired with a measured mode, -1 if it is unpaired."""
        for m, f, _ in self.pairs:
            if m == measured_index:
                return f
        return -1


def pair_modes(
    measured_shapes,
    fe_shapes,
    *,
    measured_freqs=None,
    fe_freqs=None,
    mac_threshold: float = MAC_THRESHOLD,
    frequency_window: float | None = None,
) -> ModePairing:
    """Pair measured and FE modes by MAC.

    Args:
        measured_shapes: (n_measured, n_sensors) shapes at the sensors.
        fe_shapes: (n_fe, n_sensors) FE shapes at the same sensors, same column order.
        measured_freqs, fe_freqs: optional (n_measured,), (n_fe,) frequencies (Hz), used for
            ``frequency_ratio`` and the window.
        mac_threshold: pairs with MAC below this are dropped (0..1).
        frequency_window: when given (with both frequency arrays), a measured mode pairs only
            with FE modes whose frequency is within this fraction of its own
            (|f_measured / f_FE - 1| <= window); e.g. ``PAIRING_FREQ_WINDOW``.

    Returns:
        The complete :class:`ModePairing`.
    """
    a = np.atleast_2d(np.asarray(measured_shapes))
    b = np.atleast_2d(np.asarray(fe_shapes))
    if a.shape[1] != b.shape[1]:
        raise ValueError(
            f"measured shapes have {a.shape[1]} sensors but FE shapes have {b.shape[1]}; "
            "expected the same sensors in the same order"
        )
    if not 0.0 <= mac_threshold <= 1.0:
        raise ValueError(f"mac_threshold {mac_threshold} must lie in [0, 1]")
    mac = mac_matrix(a, b)
    allowed = np.ones(mac.shape, bool)
    if frequency_window is not None:
        if measured_freqs is None or fe_freqs is None:
            raise ValueError("frequency_window needs measured_freqs and fe_freqs")
        ratio = np.asarray(measured_freqs, float)[:, None] / np.asarray(fe_freqs, float)[None, :]
        allowed = np.abs(ratio - 1.0) <= frequency_window
    # out of the window a pair scores below any MAC, so it is never kept (even at threshold 0)
    rows, cols = linear_sum_assignment(np.where(allowed, mac, -1.0), maximize=True)
    keep = allowed[rows, cols] & (mac[rows, cols] >= mac_threshold)
    pairs = tuple(
        (int(r), int(c), float(mac[r, c])) for r, c in zip(rows[keep], cols[keep])
    )
    ratio = np.full(len(pairs), np.nan)
    if measured_freqs is not None and fe_freqs is not None:
        fm = np.asarray(measured_freqs, dtype=float)
        ff = np.asarray(fe_freqs, dtype=float)
        ratio = np.array([fm[r] / ff[c] for r, c, _ in pairs])
    return ModePairing(
        pairs=pairs,
        unpaired_measured=tuple(sorted(set(range(a.shape[0])) - {p[0] for p in pairs})),
        unpaired_fe=tuple(sorted(set(range(b.shape[0])) - {p[1] for p in pairs})),
        mac=mac,
        frequency_ratio=ratio,
    )
