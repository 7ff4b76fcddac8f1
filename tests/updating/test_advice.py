"""Finite-difference sensitivities behind the updating advice (fe_update.updating.advice)."""
from pathlib import Path

import numpy as np

from fe_update.model import load_model
from fe_update.updating.advice import fe_sensitivity

EXAMPLE_MODEL = Path(__file__).parents[2] / "models" / "example_bridge.toml"
STIFFNESS_KEYS = ("deck.E_Pa", "girder.E_Pa", "bearings.vertical_N_m",
                  "bearings.longitudinal_N_m", "bearings.transverse_N_m")


def test_sensitivities_at_an_upper_bound_sum_to_one_half():
    """Reference: homogeneity of the eigenproblem. Every stiffness of the model scales with one
    of the five keys, so scaling all by (1 + h) scales each frequency by sqrt(1 + h) and the
    log-sensitivities d ln f / d ln p sum to 1/2 per mode (to O(h) for one-sided steps). The
    deck's E sits on its upper bound, so its step must go inwards instead of leaving the
    bounds (it used to stop the advice with a bounds error)."""
    model = load_model(EXAMPLE_MODEL)
    upper = next(p.upper for p in model.update.parameters if p.key == "deck.E_Pa")
    x = np.array([upper, model.girder.E_Pa, model.bearings.vertical_N_m,
                  model.bearings.longitudinal_N_m, model.bearings.transverse_N_m])
    sensors = np.array([[6.0, -2.4], [12.0, 0.0], [18.0, 2.4]])
    sens = fe_sensitivity(model, STIFFNESS_KEYS, x, sensors, n_modes=4)
    np.testing.assert_allclose(sens.S.sum(axis=1), 0.5, atol=0.01)
