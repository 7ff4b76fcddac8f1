"""FE forward: parallel design-point runs agree with direct modal analyses."""

import numpy as np
import pytest

from fe_update.fe import modal_analysis
from fe_update.model import load_model, with_values
from fe_update.updating.forward import FEForward, physical_minimum
from tests.updating.synthetic import coarse_model_file


@pytest.mark.slow
def test_parallel_forward_matches_direct_modal_analysis(tmp_path):
    """Reference: fe_update.fe.modal_analysis of each parameter point, run one by one; the
    forward keeps the vertical (bending/torsion) modes and drops lateral/longitudinal ones."""
    model = load_model(coarse_model_file(tmp_path))
    keys = ("deck.E_Pa", "bearings.vertical_N_m")
    pts = np.array([[2.2e10, 6e8], [3.1e10, 3e9]])
    xy = np.array([[6.0, -3.6], [12.0, 1.2], [18.0, 3.6]])
    freqs, shapes = FEForward(model, keys, xy, n_modes=4, n_jobs=2)(pts)
    assert freqs.shape == (2, 4) and shapes.shape == (2, 4, 3)
    for p, row in enumerate(pts):
        modes = modal_analysis(with_values(model, dict(zip(keys, row))), n_modes=12)
        keep = [i for i, d in enumerate(modes.descriptions)
                if d.startswith(("vertical", "torsion"))][:4]
        np.testing.assert_allclose(freqs[p], modes.frequencies_hz[keep], rtol=1e-8)
        np.testing.assert_allclose(np.abs(shapes[p]), np.abs(modes.vertical_at(xy)[keep]),
                                   rtol=1e-6, atol=1e-12)
    assert physical_minimum(model, "bearings.vertical_N_m") == 0.0
