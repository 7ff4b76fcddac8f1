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
from fe_update.identify.identification import IdentifyOptions
from fe_update.identify.workbook_runs import identify_workbook_run
from fe_update.model import load_model
from fe_update.vbi.bridge import fe_bridge
from fe_update.workbook import read_workbook

ROOT = Path(__file__).resolve().parents[2]
TOLERANCE = {"front_sprung_mass_kg": 0.05, "rear_sprung_mass_kg": 0.05,
             "front_suspension_N_m": 0.05, "rear_suspension_N_m": 0.05,
             "front_suspension_damping_Ns_m": 0.15, "rear_suspension_damping_Ns_m": 0.15}


@pytest.mark.slow
@pytest.mark.parametrize("run_id, seed", [("R1", 0), ("R3", 1)])
def test_example_workbook_truck_identified(run_id, seed):
    """Reference: the truth file's truck (Model-1: 5600 / 11400 kg sprung masses,
    4.6e5 / 8.5e5 N/m suspensions, 1.2e4 / 1.7e4 N s/m dampers). 1000 particles, default
    options, the workbook's surveyed profile as the road. Masses and stiffnesses within 5 %,
    dampers within 15 %, and the 95 % interval covers the truth for at least 4 of the 6
    parameters (measured: errors <= 1.5 %, the rear sprung mass - 0.2 % std - is the one
    parameter whose interval misses it by ~0.5 %, from the 0.1 mm rounding of the survey)."""
    truth_doc = json.loads((ROOT / "field_data" / "example_bridge.truth.json").read_text())
    truck = truth_doc["runs"]["truck"]
    bridge_model = true_model(load_model(ROOT / "models" / "example_bridge.toml"),
                              truth_doc["changes_factor"])
    bridge = fe_bridge(bridge_model, truth_doc["runs"]["bridge_modes"])
    wb = read_workbook(ROOT / "field_data" / "example_bridge.xlsx")
    res = identify_workbook_run(wb, bridge, run_id, IdentifyOptions(n_particles=1000),
                                seed=seed)
    true = np.array([truck[n] for n in res.names])
    rel = res.mean / true - 1.0
    print(run_id, seed, dict(zip(res.aliases, np.round(100 * rel, 2))),
          "std %", np.round(100 * res.std / true, 2))
    limits = np.array([TOLERANCE[n] for n in res.names])
    assert np.all(np.abs(rel) < limits)
    covered = (res.ci95[0] <= true) & (true <= res.ci95[1])
    assert covered.sum() >= 4
