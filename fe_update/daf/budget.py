"""Work of a DAF study, known from the study file alone (:mod:`fe_update.budget`).

Every cell is a batch of ``study.samples`` passages (:mod:`fe_update.scenario.budget`). The
bound takes the worst cell: the longest span and vehicle, the lowest speed and the smallest
time step the solver can choose. The automatic step of
:func:`fe_update.vbi.solver.default_time_step` is never below
min(1/(20 f_cap), 1/(10 v n_max), L/(v min_steps)), so a passage has at most
(run-up + L + vehicle length) · max(20 f_cap / v, 10 n_max, min_steps / L) steps.
Steps: cells × samples × that bound. Memory: one cell's passage batch (``jobs`` of them at
once in worker processes; every cell of a ``model_comparison``, which keeps their responses).
A cell streams its samples in chunks whose histories stay within
:data:`~fe_update.daf.cells.MEMORY_BUDGET_BYTES` (:func:`~fe_update.daf.cells.run_cell`), so
the batch is one chunk. A chunk holds budget / (8 steps channels) samples at the steps the
cell runs, which lie below the bound by at most STEP_BOUND_MARGIN; the chunk is taken that
much larger than at the bound, so that it bounds the real one.
Measured on the shipped studies: the step bound is 1.5–2.3 times the steps run, the memory
bound 2.3–4.9 times the peak (``tests/hostile/test_budget.py``).
"""

from __future__ import annotations

from pathlib import Path

from fe_update.budget import Estimate
from fe_update.conventions import kmh_to_m_s
from fe_update.daf import cells
from fe_update.daf.study_file import DEFAULT_SPEED_KMH, StudyFile
from fe_update.scenario import build_vehicle
from fe_update.scenario.budget import BASE_BYTES, passage_estimate
from fe_update.scenario.build import bridge_model

#: extra stations of a cell that keeps its response (L/4, L/2, 3L/4)
KEPT_STATIONS = 3
#: the step bound over the steps a cell runs, at most (measured 1.5-2.3 on the shipped studies)
STEP_BOUND_MARGIN = 4.0


def _vehicles(study: StudyFile) -> list:
    return list(study.vehicles.values()) if study.vehicles else [study.vehicle]


def _speeds_m_s(study: StudyFile) -> list[float]:
    speeds = list(study.grid.speeds_kmh or [])
    speeds += [v.speed_kmh or DEFAULT_SPEED_KMH for v in _vehicles(study)]
    return [kmh_to_m_s(s) for s in speeds]


def _spans_m(study: StudyFile, base_dir: Path, source: str) -> list[float]:
    """Spans a cell may have (m); an FE bridge's are its model file's (named by the study
    file ``source``)."""
    if study.bridge.is_fe:
        return list(bridge_model(study.bridge, base_dir, source).geometry.spans_m)
    return list(study.grid.spans_m or []) + [study.bridge.span_m]


def _length_m(study: StudyFile, spans: list[float]) -> float:
    """Longest bridge a cell may have (m): an FE bridge is continuous over its spans."""
    return float(sum(spans)) if study.bridge.is_fe else max(spans)


def _vehicle_size(study: StudyFile) -> tuple[float, int]:
    """(longest vehicle length m, most wheels) over the study's vehicles and axle spacings."""
    built = [build_vehicle(v) for v in _vehicles(study)]
    longest = max(v.length_m for v in built)
    if study.grid.axle_spacings_m:
        longest += max(study.grid.axle_spacings_m)
    return longest, max(v.n_wheels for v in built)


def _vehicle_dofs(study: StudyFile) -> int:
    """Vehicle DOFs recorded (the response of a kept cell includes the vehicle's)."""
    kept = study.study.type in ("response_statistics", "model_comparison")
    return max(build_vehicle(v).n_dof for v in _vehicles(study)) if kept else 0


def steps_per_passage(study: StudyFile, length_m: float, vehicle_length_m: float,
                      speed_m_s: float, shortest_span_m: float) -> float:
    """Upper bound of the time steps of one passage (see the module docstring)."""
    solver, road = study.solver, study.road
    distance = road.run_up_m() + length_m + vehicle_length_m
    if solver.dt_s:
        return distance / (speed_m_s * solver.dt_s) + 2
    rate = max(20.0 * solver.f_cap_hz / speed_m_s, solver.min_steps / shortest_span_m)
    if road.rough:
        rate = max(rate, 10.0 * road.band_cycles_m[1])
    return distance * rate + 2


def study_estimate(study: StudyFile, n_cells: int, source: str = "study",
                   base_dir: Path = Path(".")) -> Estimate:
    """Memory and steps of ``study`` (read from ``source``; an FE bridge's model path is
    relative to ``base_dir``) with ``n_cells`` cells."""
    s = study.study
    spans = _spans_m(study, base_dir, source)
    length = _length_m(study, spans)
    vehicle_length, n_wheels = _vehicle_size(study)
    n_steps = steps_per_passage(study, length, vehicle_length, min(_speeds_m_s(study)),
                                min(spans))
    n_stations = (s.span_stations if s.daf_over == "span" else 1) + KEPT_STATIONS
    n_modes = max(list(study.grid.bridge_modes or []) + [study.bridge.modes])
    channels = cells.history_channels(n_stations, n_wheels, n_modes if study.bridge.is_fe else 0,
                                      _vehicle_dofs(study))
    chunk = int(min(s.samples, max(1.0, STEP_BOUND_MARGIN * cells.MEMORY_BUDGET_BYTES
                                   // (8.0 * n_steps * channels))))
    cell = passage_estimate(
        "one chunk of a cell", n_batch=chunk, n_steps=n_steps, n_wheels=n_wheels, n_modes=n_modes,
        n_stations=n_stations, road=study.road, length_m=length,
        vehicle_length_m=vehicle_length, vehicle_dofs=_vehicle_dofs(study), base_bytes=0.0)
    at_once = n_cells if s.type == "model_comparison" else min(s.jobs, n_cells)
    return Estimate(
        what=(f"{source}: the {s.type} study ({n_cells} cell(s) x {s.samples:,} samples x up to "
              f"{n_steps:,.0f} time steps)"),
        memory_bytes=cell.memory_bytes * at_once + BASE_BYTES,
        steps=cell.steps / chunk * s.samples * n_cells,
        hint="use fewer samples or grid values, a larger solver.dt_s or road.dx_m")
