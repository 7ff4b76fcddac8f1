"""The acceptance records of the identification (issue 11, item 6): workbooks whose truck
runs come from :mod:`fe_update.examples.independent_runs`, each with its truth.

One case = one workbook: the example bridge's true model (the example's stated changes),
its sensor layout, four runs (40 and 70 km/h on both lanes, each driven away from its own
end), one road realisation with its survey, one weighing. Cases differ by their seed (road,
survey, weighing, noise) and truck (Model-1 or Model-3); the NON_RAYLEIGH_CASES by their
deck's damping too (flat, not of the Rayleigh form). The workbook has a ``modes`` sheet
(the first 8 modes of the true model on its own mesh at the sensors, scaled to a unit
largest ordinate, with the true bridge's damping of each mode as an OMA would estimate it:
:func:`oma_damping_estimates`) in place of an ambient record: the
acceptance is about the runs, and the identification reads only the sheet's damping (its
law for the bridge modes). ``tools/make_identify_records.py`` writes them; the tests read
them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from fe_update.examples.field_test import sensor_layout, true_model
from fe_update.examples.independent_runs import (
    TRUE_MODEL1,
    TRUE_MODEL3,
    GeneratorSpec,
    RunSpec,
    case_stream,
    exact_profile,
    make_independent_runs,
    road_and_survey,
    true_damping_ratios,
)
from fe_update.workbook import FieldWorkbook, MeasuredModes, Profile, TestInfo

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
    """name (file stem), truck ('model1' | 'model3'), seed, the chain bridge's damping_law
    (:class:`GeneratorSpec`) and the folder of its files (under the tests' data)."""

    name: str
    truck: str
    seed: int
    damping_law: str = "rayleigh"
    folder: str = ""


CASES = tuple(Case(f"model1_seed{s}", "model1", s) for s in range(1, 6)) + (
    Case("model3_seed1", "model3", 101),)

#: the folder (under the tests' data) of the decks whose damping is not Rayleigh
NON_RAYLEIGH_FOLDER = "non_rayleigh"
#: decks whose damping is flat (2.5 %, the model file says 2 %), not of the Rayleigh form
#: the identifier's measured law fits: how much of that law's gain is by construction
NON_RAYLEIGH_CASES = tuple(Case(f"model1_flat_seed{s}", "model1", s, "flat",
                                NON_RAYLEIGH_FOLDER) for s in range(6, 11))

TRUCKS = {"model1": TRUE_MODEL1, "model3": TRUE_MODEL3}


#: relative std of a measured modal damping ratio (an OMA estimate's scatter)
OMA_DAMPING_SCATTER = 0.2


def oma_damping_estimates(frequencies_hz, truth: dict, seed: int) -> np.ndarray:
    """Damping ratios (n,) of the ``modes`` sheet: the true bridge's damping at each mode
    (:func:`true_damping_ratios` of ``truth['bridge']``) with a relative error of
    OMA_DAMPING_SCATTER (std) from the stream ``default_rng([seed, 3])`` (not the records'),
    rounded to 1e-5."""
    true = true_damping_ratios(frequencies_hz, truth["bridge"])
    err = 1.0 + OMA_DAMPING_SCATTER * np.random.default_rng([seed, 3]).standard_normal(true.size)
    return np.round(true * err, 5)


@dataclass(frozen=True)
class _Spec:
    """What make_independent_runs reads of the field-test spec."""

    fs_hz: float
    seed: int


def acceptance_case(model, case: Case, gen: GeneratorSpec | None = None, fs_hz=100.0):
    """(FieldWorkbook, truth) of one case on the nominal bridge ``model`` (``gen``: the
    chain's choices, default :class:`GeneratorSpec`)."""
    true = true_model(model, BRIDGE_CHANGES)
    sensors = sensor_layout(model, (0.25, 0.5, 0.75))
    runs, vehicles, profile, truth = make_independent_runs(
        true, sensors, _Spec(fs_hz, case.seed), runs=ACCEPTANCE_RUNS,
        truck=TRUCKS[case.truck], gen=replace(gen or GeneratorSpec(),
                                              damping_law=case.damping_law))
    info = TestInfo(bridge=model.name, date="2026-11-12", sampling_rate_hz=fs_hz,
                    acceleration_unit="m/s2")
    wb = FieldWorkbook(path="", test_info=info, sensors=sensors,
                       modes=modes_sheet(true, sensors, truth, case.seed), runs=runs,
                       vehicles=vehicles, profile=profile)
    truth.update(case=case.name, seed=case.seed, bridge_changes=BRIDGE_CHANGES,
                 model=model.name)
    return wb, truth


def modes_sheet(true, sensors, truth: dict, seed: int) -> MeasuredModes:
    """The ``modes`` sheet of a case (module docstring) on the true model ``true``."""
    from fe_update.fe import modal_analysis

    modes = modal_analysis(true, 8)
    shapes = modes.vertical_at(np.array([[s.x_m, s.y_m] for s in sensors]))
    return MeasuredModes(frequencies_hz=np.round(modes.frequencies_hz, 4),
                         damping_ratios=oma_damping_estimates(modes.frequencies_hz, truth, seed),
                         shapes=np.round(shapes / np.abs(shapes).max(axis=1, keepdims=True), 5),
                         sensor_ids=tuple(s.sensor_id for s in sensors),
                         mode_numbers=tuple(range(1, modes.n_modes + 1)))


def with_new_modes_sheet(model, wb: FieldWorkbook, truth: dict) -> FieldWorkbook:
    """A case's workbook with its ``modes`` sheet made again by :func:`modes_sheet` (the
    records, which take minutes to make, kept: the sheet draws from its own stream)."""
    true = true_model(model, truth["bridge_changes"])
    return replace(wb, modes=modes_sheet(true, wb.sensors, truth, truth["seed"]))


def case_roads(model, truth: dict) -> tuple[Profile, Profile]:
    """(the surveyed profile, the true road's error-free profile) of the case whose truth
    file is ``truth``, on the nominal bridge ``model``: its chain's stream drawn again
    (:func:`~fe_update.examples.independent_runs.road_and_survey`), so the first must be the
    workbook's ``profile`` sheet; the second is what the identifier would get if it knew the
    road (the acceptance study's oracle)."""
    gen = GeneratorSpec(**{k: tuple(v) if isinstance(v, list) else v
                           for k, v in truth["spec"].items()})
    true = true_model(model, truth["bridge_changes"])
    road, surveyed, _ = road_and_survey(true, gen, case_stream(truth["seed"]))
    return surveyed, exact_profile(road, gen, length_m=float(sum(true.geometry.spans_m)))
