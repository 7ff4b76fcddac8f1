"""Pairing by MAC (optimal assignment), not by order."""

import numpy as np

from fe_update.oma import pair_modes
from tests.oma._systems import deck_shapes


def test_order_swap_is_paired_by_shape():
    """Reference: measured = FE shapes (+5 % perturbation) listed in another order."""
    s = deck_shapes()
    fe = np.array([s["bending 1"], s["torsion 1"], s["bending 2"], s["torsion 2"]])
    rng = np.random.default_rng(0)
    order = [1, 0, 3, 2]  # torsion 1 measured below bending 1, etc.
    measured = fe[order] + 0.05 * rng.standard_normal((4, 8))
    p = pair_modes(measured, fe, measured_freqs=[5.0, 5.2, 14.0, 15.0],
                   fe_freqs=[5.1, 5.0, 15.0, 14.5])
    assert [(m, f) for m, f, _ in p.pairs] == [(0, 1), (1, 0), (2, 3), (3, 2)]
    assert min(mac for _, _, mac in p.pairs) > 0.95
    np.testing.assert_allclose(p.frequency_ratio, [5.0 / 5.0, 5.2 / 5.1, 14.0 / 14.5, 1.0])


def test_measured_mode_without_fe_counterpart_is_unpaired():
    """Reference: torsion 2 is measured but missing in the FE set; MAC(t2, others) = 0."""
    s = deck_shapes()
    fe = np.array([s["bending 1"], s["torsion 1"], s["bending 2"]])
    measured = np.array([s["bending 1"], s["torsion 2"], s["bending 2"]])
    p = pair_modes(measured, fe)
    assert [(m, f) for m, f, _ in p.pairs] == [(0, 0), (2, 2)]
    assert p.unpaired_measured == (1,)
    assert p.unpaired_fe == (1,)
    assert p.mac.shape == (3, 3)
    assert p.mac[1].max() < 1e-12


def test_frequency_window_keeps_a_mode_from_a_look_alike_far_away():
    """Reference: by construction. At a few deck sensors a higher mode can look like a lower
    one (here an exact copy of bending 2 at 3.5 x its frequency: MAC 1, against 0.99 for its
    true partner, bending 2 with a little torsion). By MAC alone the measured mode pairs with
    the copy; within a 25 % window it pairs with its partner, and the copy is left
    unpaired."""
    s = deck_shapes()
    near = s["bending 2"] + 0.1 * s["torsion 1"]
    measured = np.array([s["bending 1"], s["bending 2"]])
    fe = np.array([s["bending 1"], near, s["bending 2"]])
    f_meas, f_fe = [5.0, 14.0], [5.1, 14.6, 49.0]
    assert [f for _, f, _ in pair_modes(measured, fe, measured_freqs=f_meas,
                                        fe_freqs=f_fe).pairs] == [0, 2]
    p = pair_modes(measured, fe, measured_freqs=f_meas, fe_freqs=f_fe, frequency_window=0.25)
    assert [(m, f) for m, f, _ in p.pairs] == [(0, 0), (1, 1)]
    assert p.unpaired_fe == (2,)
    assert 0.98 < p.pairs[1][2] < 0.999
    # a threshold of 0 keeps every pair in the window, none outside it
    alone = pair_modes(measured[1:], fe[2:], measured_freqs=[14.0], fe_freqs=[49.0],
                       mac_threshold=0.0, frequency_window=0.25)
    assert alone.pairs == () and alone.unpaired_measured == (0,)
