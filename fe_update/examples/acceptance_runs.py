"""The acceptance records of the identification (issue 11, item 6): workbooks whose truck
runs come from :mod:`fe_update.examples.independent_runs`, each with its truth.

One case = one workbook: the example bridge's true model (the example's stated changes),
its sensor layout, four runs (40 and 70 km/h on both lanes, each driven away from its own
end), one road realisation with its survey, one weighing. Cases differ by their seed (road,
survey, weighing, noise) and truck (Model-1 or Model-3). The workbook has a ``modes`` sheet
(the first 8 modes of the true model on its own mesh at the sensors, scaled to a unit
largest ordinate, damping at the model's ratio) in place of an ambient record: the
acceptance is about the runs, and the identification does not read that sheet. ``tools/make_identify_records.py`` writes them; the tests read them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fe_update.examples.field_test import sensor_layout, true_model
from fe_update.examples.independent_runs import (
    TRUE_MODEL1,
    TRUE_MODEL3,
    GeneratorSpec,
    RunSpec,
    make_independent_runs,
)
from fe_update.workbook import FieldWorkbook, MeasuredModes, TestInfo

#: the true bridge: the shipped example's stated changes on models/example_bridge.toml
BRIDGE_CHANGES = {"deck.E_Pa": 0.88, "girder.E_Pa": 1.08, "bearings.vertical_N_m": 0.6}

#: two speeds x two lanes; entry times on the 2 kHz simulation grid but off the 100 Hz one
ACCEPTANCE_RUNS = (
    RunSpec("R1", 40.0, -1.75, +1, 2.0125),
    RunSpec("R2", 40.0, +1.75, -1, 1.5035),
    RunSpec("R3", 70.0, -1.75, +1, 1.7505),
    RunSpec("R4", 70.0, +1.75, -1, 2.2060),
)


@dataclass(frozen=True)
class Case:
    """name (file stem), truck ('model1' | 'model3'), seed."""

    name: str
    truck: str
    seed: int


CASES = tuple(Case(f"model1_seed{s}", "model1", s) for s in range(1, 6)) + (
    Case("model3_seed1", "model3", 101),)

TRUCKS = {"model1": TRUE_MODEL1, "model3": TRUE_MODEL3}


@dataclass(frozen=True)
class _Spec:
    """What make_independent_runs reads of the field-test spec."""

    fs_hz: float
    seed: int


def acceptance_case(model, case: Case, gen: GeneratorSpec | None = None, fs_hz=100.0):
    """(FieldWorkbook, truth) of one case on the nominal bridge ``model`` (``gen``: the
    chain's choices, default :class:`GeneratorSpec`)."""
    from fe_update.fe import modal_analysis

    true = true_model(model, BRIDGE_CHANGES)
    sensors = sensor_layout(model, (0.25, 0.5, 0.75))
    runs, vehicles, profile, truth = make_independent_runs(
        true, sensors, _Spec(fs_hz, case.seed), runs=ACCEPTANCE_RUNS,
        truck=TRUCKS[case.truck], gen=gen or GeneratorSpec())
    modes = modal_analysis(true, 8)
    xy = np.array([[s.x_m, s.y_m] for s in sensors])
    shapes = modes.vertical_at(xy)
    sheet = MeasuredModes(frequencies_hz=np.round(modes.frequencies_hz, 4),
                          damping_ratios=np.full(modes.n_modes, true.damping.ratio),
                          shapes=np.round(shapes / np.abs(shapes).max(axis=1, keepdims=True),
                                          5),
                          sensor_ids=tuple(s.sensor_id for s in sensors),
                          mode_numbers=tuple(range(1, modes.n_modes + 1)))
    info = TestInfo(bridge=model.name, date="2026-11-12", sampling_rate_hz=fs_hz,
                    acceleration_unit="m/s2")
    wb = FieldWorkbook(path="", test_info=info, sensors=sensors, modes=sheet, runs=runs,
                       vehicles=vehicles, profile=profile)
    truth.update(case=case.name, seed=case.seed, bridge_changes=BRIDGE_CHANGES,
                 model=model.name)
    return wb, truth
