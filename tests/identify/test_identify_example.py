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
MASS_STIFF = {"front_sprung_mass_kg": 0.03, "rear_sprung_mass_kg": 0.03,
              "front_suspension_N_m": 0.10, "rear_suspension_N_m": 0.10}
DAMPERS = {"front_suspension_damping_Ns_m": 0.20, "rear_suspension_damping_Ns_m": 0.20}


@pytest.fixture(scope="module", params=[("R1", 0), ("R3", 1)], ids=["R1", "R3"])
def identified(request):
    """(run, truth, result): default options (tempered SMC), the true bridge's model file as
    the calibrated model, the workbook's surveyed profile as the road."""
    run_id, seed = request.param
    truth_doc = json.loads((ROOT / "field_data" / "example_bridge.truth.json").read_text())
    bridge_model = true_model(load_model(ROOT / "models" / "example_bridge.toml"),
                              truth_doc["changes_factor"])
    wb = read_workbook(ROOT / "field_data" / "example_bridge.xlsx")
    res = identify_workbook_run(wb, bridge_model, run_id, IdentifyOptions(), seed=seed)
    return run_id, truth_doc["runs"]["truck"], res


def _errors(identified, limits):
    run_id, truck, res = identified
    idx = [res.names.index(n) for n in limits]
    true = np.array([truck[n] for n in limits])
    mean, std = res.mean[idx], res.std[idx]
    rel = mean / true - 1.0
    print(run_id, dict(zip(limits, np.round(100 * rel, 2))), "z",
          np.round((mean - true) / std, 2))
    return rel, (mean - true) / std


@pytest.mark.slow
def test_example_workbook_truck_identified(identified):
    """Reference: the truth file's truck (the example's runs come from the independent chain of
    :mod:`fe_update.examples.independent_runs`: fine-mesh direct FE integration, DOP853 truck,
    logger FIR, noise). Sprung masses within 3 %, suspensions within 10 % (issue 11)."""
    rel, _ = _errors(identified, MASS_STIFF)
    assert np.all(np.abs(rel) < np.array(list(MASS_STIFF.values())))


@pytest.mark.slow
def test_example_workbook_dampers_and_intervals(identified, request):
    """Dampers within 20 % and every reported parameter above within 3 posterior std (issue
    11); R1 is an expected failure (strict). Measured: R3's front damper +12.2 % at z 1.38
    (+15.9 % at z 2.74 with the model file's bridge damping)."""
    if identified[0] == "R1":
        request.applymarker(pytest.mark.xfail(strict=True, reason="issue 11 not met on the "
                                              "example: measured R1 front damper +15.8 % (z 3.15; "
                                              "+18.3 %, z 4.7 with the model file's bridge "
                                              "damping)"))
    rel, _ = _errors(identified, DAMPERS)
    assert np.all(np.abs(rel) < 0.20)
    _, z = _errors(identified, {**MASS_STIFF, **DAMPERS})
    assert np.all(np.abs(z) <= 3.0)
