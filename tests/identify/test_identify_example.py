"""Vehicle identification on the shipped example workbook (``field_data/example_bridge.xlsx``).

Reference: the generator's truth file ``field_data/example_bridge.truth.json`` (``runs.truck``:
the true Model-1 truck; ``changes_factor``: the true bridge, rebuilt here with
``fe_update.examples.field_test.true_model`` as the calibrated model the CLI would be given).
Nothing here compares the identifier with its own output.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fe_update.examples.field_test import true_model
from fe_update.identify.options import IdentifyOptions
from fe_update.identify.workbook_runs import identify_workbook_run
from fe_update.model import load_model
from fe_update.workbook import read_workbook

ROOT = Path(__file__).resolve().parents[2]
#: issue 11's acceptance limits (relative error of the posterior mean)
TOLERANCE = {"front_sprung_mass_kg": 0.03, "rear_sprung_mass_kg": 0.03,
             "front_suspension_N_m": 0.10, "rear_suspension_N_m": 0.10,
             "front_suspension_damping_Ns_m": 0.20, "rear_suspension_damping_Ns_m": 0.20}


@pytest.mark.slow
@pytest.mark.parametrize("run_id, seed", [("R1", 0), ("R3", 1)])
def test_example_workbook_truck_identified(run_id, seed):
    """Reference: the truth file's truck (the example's runs come from the independent chain of
    :mod:`fe_update.examples.independent_runs`: fine-mesh direct FE integration, DOP853 truck,
    logger FIR, noise). Default options (tempered SMC), the true bridge's model file as the
    calibrated model: sprung masses within 3 %, suspensions within 10 %, dampers within 20 %,
    each within 3 posterior std of the truth."""
    truth_doc = json.loads((ROOT / "field_data" / "example_bridge.truth.json").read_text())
    truck = truth_doc["runs"]["truck"]
    bridge_model = true_model(load_model(ROOT / "models" / "example_bridge.toml"),
                              truth_doc["changes_factor"])
    wb = read_workbook(ROOT / "field_data" / "example_bridge.xlsx")
    res = identify_workbook_run(wb, bridge_model, run_id, IdentifyOptions(), seed=seed)
    idx = [res.names.index(n) for n in TOLERANCE]
    true = np.array([truck[n] for n in TOLERANCE])
    mean, std = res.mean[idx], res.std[idx]
    rel = mean / true - 1.0
    print(run_id, seed, dict(zip(TOLERANCE, np.round(100 * rel, 2))),
          "z", np.round((mean - true) / std, 2))
    assert np.all(np.abs(rel) < np.array(list(TOLERANCE.values())))
    assert np.all(np.abs(mean - true) <= 3 * std)
