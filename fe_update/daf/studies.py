"""DAF study runners: Monte Carlo over roughness samples on analytical beam bridges.

One *cell* is one bridge + vehicle + road setting; its ``n_samples`` roughness realisations
run as ONE batched VBI passage (``fe_update.vbi.simulate``, batch axis = samples), so a cell
costs one time-stepping loop whatever the sample count. Each study sweeps cells over a grid
and returns a complete :class:`fe_update.daf.result.StudyResult`.

Randomness: one ``numpy.random.Generator`` per study, seeded from ``[study].seed`` (or the
CLI ``--seed``); every cell draws its profiles from a child generator spawned in grid order,
so a cell's samples do not depend on how many cells ran before it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from fe_update.conventions import kmh_to_m_s
from fe_update.daf.codes import code_values, irc6_impact_factor, ohbdc_1983_dla
from fe_update.daf.result import BandPanel, ContourPanel, CurvePanel, HistogramPanel, StudyResult
from fe_update.daf.static import modal_point_influence, ss_point_influence, wheel_static_crawl
from fe_update.daf.statistics import (
    DAFStatistics,
    EnsembleStatistics,
    daf_samples,
    daf_statistics,
    ensemble_statistics,
)
from fe_update.daf.study_file import DEFAULT_SPEED_KMH, StudyFile
from fe_update.errors import InputError
from fe_update.progress import NO_PROGRESS
from fe_update.scenario import build_bridge, build_road, build_vehicle, time_step
from fe_update.scenario.specs import BridgeSpec, mass_keys
from fe_update.vbi import simulate

DEFINITION = (
    "DAF = max over the passage of the dynamic response / max of the static response, per "
    "roughness sample. Response: {response} ({sense}) at {where}. Static response: the same "
    "vehicle's static wheel loads crawling over the bridge ({static}). Reported over samples: "
    "mean, standard deviation (ddof 1) and 95th percentile. The passage window runs from the "
    "front wheel entering the bridge until the last wheel leaves it (the approach run-up is "
    "excluded).")


@dataclass(frozen=True)
class CellResult:
    """One grid cell: DAF distribution and the data behind it.

    ``daf`` over samples; ``static_peak`` (m or N m); ``dynamic_peak_mean`` mean over samples
    of the peak dynamic response; ``f1_hz`` first bending frequency; ``span_m``;
    ``loss_of_contact`` fraction of samples where some wheel lost contact; ``response`` the
    VBI response (kept only where a study plots histories, else None).
    """

    params: dict
    span_m: float
    f1_hz: float
    static_peak: float
    dynamic_peak_mean: float
    daf: DAFStatistics
    loss_of_contact: float
    response: object | None


# ------------------------------------------------------------------------------ builders
def bridge_properties(spec: BridgeSpec, span_m: float | None = None) -> tuple[float, float]:
    """(EI N m^2, mass kg/m) of the beam at ``span_m`` under ``spec.span_scaling``.

    ``fixed_section``: EI and mass as given. ``frequency_relation``: mass per length as given
    and EI chosen so that the first frequency follows ``f1 = coefficient_hz * L^-exponent``:
    ``EI = m (2 L^2 f1 / pi)^2`` (from ``f1 = (pi / (2 L^2)) sqrt(EI/m)``).
    """
    L = spec.span_m if span_m is None else float(span_m)
    sc = spec.span_scaling
    if span_m is None or sc.mode == "fixed_section":
        return spec.EI_Nm2, spec.mass_kg_m
    f1 = sc.coefficient_hz * L ** (-sc.exponent)
    return spec.mass_kg_m * (2.0 * L**2 * f1 / np.pi) ** 2, spec.mass_kg_m


def make_bridge(spec: BridgeSpec, span_m: float | None = None, n_modes: int | None = None):
    """Analytical simply supported beam of a cell (:func:`fe_update.scenario.build_bridge`)."""
    L = spec.span_m if span_m is None else float(span_m)
    EI, _ = bridge_properties(spec, span_m)
    return build_bridge(spec.model_copy(update={
        "span_m": L, "EI_Nm2": EI, "modes": spec.modes if n_modes is None else int(n_modes)}))


def make_vehicle(spec, n_batch: int, overrides: dict | None = None, mass_factor: float = 1.0):
    """Batched VBI vehicle: ``n_batch`` identical members (one per sample), with the cell's
    overrides and its mass factor on the sprung masses (:func:`fe_update.scenario.build_vehicle`)."""
    overrides = dict(overrides or {})
    if mass_factor != 1.0:
        for key in mass_keys(spec):
            overrides[key] = np.asarray(getattr(spec, key), float) * mass_factor
    return build_vehicle(spec, n_batch, overrides)


def make_road(study: StudyFile, span_m: float, vehicle_length_m: float, n_samples: int,
              rng: np.random.Generator, settlement_m: float | None = None,
              road_class: str | None = None):
    """Batched road of a cell (:func:`fe_update.scenario.build_road`): the study's road with the
    cell's settlement depth and roughness class; a smooth road has one (zero) sample."""
    update = {}
    if settlement_m is not None:
        update["settlement_depth_m"] = float(settlement_m)
    if road_class is not None:
        update["class_"] = road_class.upper()
    road, _ = build_road(study.road.model_copy(update=update), span_m, [span_m],
                         vehicle_length_m, rng, n_samples)
    return road


def daf_stations(study: StudyFile, span_m: float) -> np.ndarray:
    """DAF stations (n_stations, 2) on the centreline: one station or interior span points."""
    s = study.study
    if s.daf_over == "span":
        x = np.linspace(0.0, span_m, s.span_stations + 2)[1:-1]
    else:
        x = np.array([s.station_m if s.station_m is not None and s.station_m < span_m
                      else span_m / 2.0])
    return np.column_stack([x, np.zeros_like(x)])


# ------------------------------------------------------------------------------ one cell
def run_cell(study: StudyFile, rng: np.random.Generator, *, vehicle_spec=None,
             span_m: float | None = None, speed_kmh: float | None = None,
             settlement_m: float | None = None, road_class: str | None = None,
             mass_factor: float = 1.0, vehicle_overrides: dict | None = None,
             n_modes: int | None = None, keep_response: bool = False,
             params: dict | None = None) -> CellResult:
    """One batched Monte Carlo cell: simulate ``samples`` roughness realisations, DAF stats."""
    s = study.study
    vspec = vehicle_spec or study.vehicle
    L = study.bridge.span_m if span_m is None else float(span_m)
    bridge = make_bridge(study.bridge, span_m, n_modes)
    vehicle = make_vehicle(vspec, s.samples, vehicle_overrides, mass_factor)
    road = make_road(study, L, vehicle.length_m, s.samples, rng, settlement_m, road_class)
    speed = kmh_to_m_s(float(speed_kmh) if speed_kmh is not None
                       else vspec.speed_kmh or DEFAULT_SPEED_KMH)
    dt = time_step(study.solver, study.road, bridge, vehicle, speed)
    stations = daf_stations(study, L)
    if keep_response:
        stations = np.vstack([stations, [[L / 4, 0.0], [L / 2, 0.0], [3 * L / 4, 0.0]]])
    resp = simulate(bridge, vehicle, road, speed, stations, vspec.lane_y_m, dt_s=dt,
                    approach_m=study.road.approach_m, record_vehicle=keep_response)
    n_daf = stations.shape[0] - (3 if keep_response else 0)
    window = resp.time_s >= -1e-12
    field = resp.disp_m if s.response == "deflection" else resp.moment_Nm
    dynamic = field[:, window, :n_daf]
    EI, _ = bridge_properties(study.bridge, span_m)
    influence = (ss_point_influence(L, EI, stations[:n_daf], s.response)
                 if s.static == "closed_form"
                 else modal_point_influence(bridge, stations[:n_daf], s.response))
    crawl = wheel_static_crawl(influence, vehicle.static_load_N, vehicle.wheel_offset_m,
                               vehicle.wheel_y_m, L, vspec.lane_y_m, s.crawl_positions)
    samples = daf_samples(dynamic, crawl.peak)
    return CellResult(
        params=dict(params or {}), span_m=L, f1_hz=float(bridge.frequencies_hz[0]),
        static_peak=float(np.mean(crawl.peak)),
        dynamic_peak_mean=float(np.mean(samples * crawl.peak)), daf=daf_statistics(samples),
        loss_of_contact=float(np.mean(np.any(resp.loss_of_contact, axis=1))),
        response=resp if keep_response else None)


def _cell_row(cell: CellResult) -> dict:
    row = dict(cell.params)
    row.update({"span_m": cell.span_m, "f1_hz": cell.f1_hz, "static_peak": cell.static_peak,
                "dynamic_peak_mean": cell.dynamic_peak_mean, **cell.daf.as_row(),
                "loss_of_contact_fraction": cell.loss_of_contact})
    for c in code_values(cell.span_m, cell.f1_hz):
        row[f"code_{c.name}"] = c.daf
    return row


# ------------------------------------------------------------------------------ helpers
def _code_lines(x, span_m: float, f1_hz: float) -> dict:
    """Code DAFs as horizontal lines over x for a fixed bridge."""
    x = np.asarray(x, float)
    return {c.name: (x, np.full(x.size, c.daf)) for c in code_values(span_m, f1_hz)}


def _code_curves_over_span(spans, f1s) -> dict:
    spans, f1s = np.asarray(spans, float), np.asarray(f1s, float)
    return {"AASHTO LRFD": (spans, np.full(spans.size, 1.33)),
            "OHBDC 1983": (spans, 1.0 + ohbdc_1983_dla(f1s)),
            "IRC:6 RC": (spans, 1.0 + irc6_impact_factor(spans, "rc")),
            "IRC:6 steel": (spans, 1.0 + irc6_impact_factor(spans, "steel"))}


def _grid(cells, xs, ys, attr="mean"):
    return np.array([[getattr(cells[(x, y)].daf, attr) for x in xs] for y in ys])


def _change_pct(values_at: Callable[[float], float], a: float, b: float) -> float:
    """Relative change from the value at a to the value at b, in %."""
    return 100.0 * (values_at(b) - values_at(a)) / values_at(a)


def _trend(grid_x, daf_row, a, b) -> float | None:
    """% change of a DAF row between x = a and x = b (linear interpolation), None if outside."""
    gx = np.asarray(grid_x, float)
    if a < gx.min() or b > gx.max():
        return None
    return _change_pct(lambda v: float(np.interp(v, gx, daf_row)), a, b)


def _acceptance_row(trend: str, seed: str, values: list[float], params: str,
                    seed_band: tuple[float, float] | None) -> dict:
    lo, hi = min(values), max(values)
    if seed_band is None:
        diff = "no seed value to compare"
    elif lo > seed_band[1]:
        diff = f"{lo - seed_band[1]:+.1f} points above the seed band"
    elif hi < seed_band[0]:
        diff = f"{hi - seed_band[0]:+.1f} points below the seed band"
    else:
        diff = "overlaps the seed band"
    return {"trend": trend, "seed (thesis ch. 6)": seed,
            "this run": f"{lo:+.1f} % to {hi:+.1f} %", "difference": diff,
            "parameters": params}


def _ticker(progress):
    """``progress.advance`` of a :class:`fe_update.progress.Progress` (a no-op for None)."""
    return (progress or NO_PROGRESS).advance


def _spawn(rng: np.random.Generator, n: int) -> list[np.random.Generator]:
    return list(rng.spawn(n))


def _run_grid(study: StudyFile, jobs: list[tuple[object, dict]], progress) -> dict:
    """Run cells ``[(key, run_cell kwargs), ...]``; child generators spawned in list order.

    ``study.study.jobs > 1`` spreads the cells over that many worker processes (joblib); the
    numbers do not change, each cell keeps its own child generator.
    """
    rngs = _spawn(np.random.default_rng(study.study.seed), len(jobs))
    tick = _ticker(progress)
    if study.study.jobs == 1:
        out = {}
        for (key, kw), rng in zip(jobs, rngs):
            out[key] = run_cell(study, rng, **kw)
            tick()
        return out
    from joblib import Parallel, delayed

    results = Parallel(n_jobs=study.study.jobs, return_as="generator")(
        delayed(run_cell)(study, rng, **kw) for (_, kw), rng in zip(jobs, rngs))
    out = {}
    for (key, _), cell in zip(jobs, results):
        out[key] = cell
        tick()
    return out


def _definition(study: StudyFile) -> str:
    s = study.study
    where = (f"the maximum over {s.span_stations} stations along the span" if s.daf_over == "span"
             else f"x = {s.station_m} m" if s.station_m is not None else "midspan")
    static = ("closed-form simply supported influence lines" if s.static == "closed_form"
              else "influence lines from the same truncated modes as the dynamic run")
    sense = "downward positive" if s.response == "deflection" else "sagging positive"
    return DEFINITION.format(response=s.response, sense=sense, where=where, static=static)


def _parameters(study: StudyFile) -> dict:
    s, b, r = study.study, study.bridge, study.road
    out = {"samples per cell": s.samples, "seed": s.seed, "response": s.response,
           "DAF over": s.daf_over, "static": s.static, "bridge span_m": b.span_m,
           "bridge EI_Nm2": b.EI_Nm2, "bridge mass_kg_m": b.mass_kg_m, "bridge modes": b.modes,
           "bridge damping_ratio": b.damping_ratio, "road profile": r.profile,
           "road class": r.class_, "road band_cycles_m": r.band_cycles_m,
           "approach_m": r.approach_m, "settlement_depth_m": r.settlement_depth_m,
           "settlement_length_m": r.settlement_length_m, "camber_rise_m": r.camber_rise_m,
           "tyre contact_length_m": r.contact_length_m}
    if s.type == "span_speed":
        sc = b.span_scaling
        out["span scaling"] = (f"fixed section EI = {b.EI_Nm2:g}, m = {b.mass_kg_m:g}"
                               if sc.mode == "fixed_section" else
                               f"m = {b.mass_kg_m:g} kg/m constant, EI so that f1 = "
                               f"{sc.coefficient_hz:g} L^-{sc.exponent:g} Hz")
    vehicles = study.vehicles or {"vehicle": study.vehicle}
    for label, v in vehicles.items():
        out[f"{label}"] = ", ".join(f"{k}={val}" for k, val in v.model_dump().items())
    return out


def _result(study, table_rows, panels, acceptance_rows, notes, t0) -> StudyResult:
    return StudyResult(
        study_type=study.study.type, title=study.study.title, definition=_definition(study),
        parameters=_parameters(study), table=pd.DataFrame(table_rows), panels=tuple(panels),
        acceptance=pd.DataFrame(acceptance_rows), notes=tuple(notes),
        elapsed_s=time.perf_counter() - t0)


# ------------------------------------------------------------------------------ studies
def response_statistics(study: StudyFile, progress=None) -> StudyResult:
    """Mean +- std histories of bridge, vehicle and contact responses, and the DAF histogram."""
    t0 = time.perf_counter()
    rng = np.random.default_rng(study.study.seed)
    cell = run_cell(study, rng, keep_response=True, params={})
    _ticker(progress)()
    resp = cell.response
    L = cell.span_m
    stations = {"L/4": -3, "L/2": -2, "3L/4": -1}
    panels = []
    for field, unit in (("disp_m", "deflection (m, down +)"), ("vel_m_s", "velocity (m/s)"),
                        ("acc_m_s2", "acceleration (m/s²)")):
        stats = {k: ensemble_statistics(getattr(resp, field)[:, :, i], resp.time_s, [k])
                 for k, i in stations.items()}
        panels.append(BandPanel(f"bridge_{field}", f"Bridge {field.split('_')[0]} at L/4, L/2, "
                                f"3L/4 (L = {L:g} m): mean ± std over {cell.daf.n_samples} "
                                "samples", unit, {k: _band(v) for k, v in stats.items()}))
    contact = ensemble_statistics(resp.contact_N, resp.time_s, resp.wheel_names)
    panels.append(BandPanel("contact_forces", "Wheel contact forces: mean ± std",
                            "contact force (N, compression +)",
                            {n: _band(contact, i) for i, n in enumerate(resp.wheel_names)}))
    if resp.vehicle_disp is not None and resp.vehicle_disp.shape[2]:
        for field, unit in (("vehicle_disp", "m or rad"), ("vehicle_vel", "m/s or rad/s"),
                            ("vehicle_acc", "m/s² or rad/s²")):
            vs = ensemble_statistics(getattr(resp, field), resp.time_s, resp.dof_names)
            panels.append(BandPanel(field, f"Vehicle DOFs ({field.split('_')[1]}): mean ± std",
                                    unit, {n: _band(vs, i) for i, n in enumerate(resp.dof_names)}))
    codes = {c.name: c.daf for c in code_values(L, cell.f1_hz)}
    panels.append(HistogramPanel("daf_histogram", f"DAF over {cell.daf.n_samples} samples "
                                 f"(mean {cell.daf.mean:.3f}, p95 {cell.daf.p95:.3f})",
                                 {"DAF": cell.daf.samples}, codes))
    notes = [(f"{resp.time_s.size} time steps of {resp.dt_s:.3g} s (run-up included, negative "
             "times); mean ± std histories are in the figures, the DAF summary in the table.")]
    return _result(study, [_cell_row(cell)], panels, [], notes, t0)


def _band(stats: EnsembleStatistics, i: int = 0):
    return stats.time_s, stats.mean[:, i], stats.std[:, i]


def roughness_speed(study: StudyFile, progress=None) -> StudyResult:
    """DAF vs vehicle speed for each ISO 8608 roughness class (fixed bridge)."""
    t0 = time.perf_counter()
    g = study.grid
    speeds, classes = list(g.speeds_kmh), [c.upper() for c in g.classes]
    cells = _run_grid(study, [((v, c), {"speed_kmh": v, "road_class": c,
                                        "params": {"speed_kmh": v, "road_class": c}})
                              for c in classes for v in speeds], progress)
    any_cell = next(iter(cells.values()))
    series = {f"class {c}": (speeds, [cells[(v, c)].daf.mean for v in speeds],
                             [cells[(v, c)].daf.std for v in speeds]) for c in classes}
    panels = [CurvePanel("daf_vs_speed", "DAF vs speed per roughness class (band: ± 1 std)",
                         "speed (km/h)", "DAF", series,
                         _code_lines(speeds, any_cell.span_m, any_cell.f1_hz))]
    if len(classes) > 1 and len(speeds) > 1:
        panels.append(ContourPanel("daf_contour", "Mean DAF: roughness class × speed",
                                   "speed (km/h)", "roughness class index (A = 0)", speeds,
                                   ["ABCDEFGH".index(c) for c in classes],
                                   _grid(cells, speeds, classes)))
    rows = [_cell_row(c) for c in cells.values()]
    return _result(study, rows, panels, [], [], t0)


def span_speed(study: StudyFile, progress=None) -> StudyResult:
    """Contour of DAF over span × speed for a family of analytical bridges."""
    t0 = time.perf_counter()
    g = study.grid
    speeds, spans = list(g.speeds_kmh), list(g.spans_m)
    cells = _run_grid(study, [((v, L), {"span_m": L, "speed_kmh": v,
                                        "params": {"speed_kmh": v, "span_m_grid": L}})
                              for L in spans for v in speeds], progress)
    z = _grid(cells, speeds, spans)
    f1s = [cells[(speeds[0], L)].f1_hz for L in spans]
    pick_v = speeds if len(speeds) <= 5 else [speeds[i] for i in
                                               np.linspace(0, len(speeds) - 1, 5).astype(int)]
    pick_L = spans if len(spans) <= 5 else [spans[i] for i in
                                             np.linspace(0, len(spans) - 1, 5).astype(int)]
    panels = [
        ContourPanel("daf_contour_span_speed", "Mean DAF over span × speed", "speed (km/h)",
                     "span (m)", speeds, spans, z),
        CurvePanel("daf_vs_span", "DAF vs span (band ± 1 std) with code values",
                   "span (m)", "DAF",
                   {f"{v:g} km/h": (spans, [cells[(v, L)].daf.mean for L in spans],
                                    [cells[(v, L)].daf.std for L in spans]) for v in pick_v},
                   _code_curves_over_span(spans, f1s)),
        CurvePanel("daf_vs_speed", "DAF vs speed (band ± 1 std)", "speed (km/h)", "DAF",
                   {f"L = {L:g} m": (speeds, [cells[(v, L)].daf.mean for v in speeds],
                                     [cells[(v, L)].daf.std for v in speeds]) for L in pick_L}),
    ]
    acceptance = _span_speed_acceptance(study, speeds, spans, z)
    notes = [(f"first bending frequency over the span family: "
             f"{', '.join(f'{L:g} m: {f:.2f} Hz' for L, f in zip(spans, f1s))}")]
    return _result(study, [_cell_row(c) for c in cells.values()], panels, acceptance, notes, t0)


WHY_SPAN_SPEED = (
    "Where the span/speed trends differ from the seed's: the seed summary gives neither its "
    "bridge family (how EI and mass change with span), its vehicle data (TATA 3516C-EX) nor "
    "its roughness class, so this run uses the documented choices above. With the mass per "
    "length constant and f1 following the span relation, f1 falls from about 7.6 Hz (15 m) "
    "to 3.5 Hz (35 m), towards the truck's body bounce and pitch frequencies (about 2-3 Hz), "
    "so the roughness-driven DAF rises with span instead of falling; with a fixed section the "
    "15 m bridge is very stiff (13 Hz) and the trend is non-monotonic. The DAF standard error "
    "of each cell mean is std/sqrt(samples), about 1 % at 30 samples.")

SEED_TRENDS = {
    "model1": [("DAF change, span 15 -> 35 m", "falls 12 % to 15 %", (-15.0, -12.0), "span")],
    "model2": [("DAF change, span 15 -> 35 m", "falls 5.4 % to 8.1 %", (-8.1, -5.4), "span"),
               ("DAF change, speed 40 -> 80 km/h", "rises 10 % to 16 %", (10.0, 16.0), "speed")],
}


def _span_speed_acceptance(study, speeds, spans, z) -> list[dict]:
    rows = []
    for trend, seed, band, axis in SEED_TRENDS.get(study.vehicle.type, []):
        if axis == "span":
            vals = [_trend(spans, z[:, j], 15.0, 35.0) for j in range(len(speeds))]
            where = f"speeds {min(speeds):g}-{max(speeds):g} km/h"
        else:
            vals = [_trend(speeds, z[i], 40.0, 80.0) for i in range(len(spans))]
            where = f"spans {min(spans):g}-{max(spans):g} m"
        vals = [v for v in vals if v is not None]
        if vals:
            rows.append(_acceptance_row(
                f"{study.vehicle.type}: {trend}", seed, vals,
                f"{where}; class {study.road.class_}; {study.study.samples} samples/cell; "
                f"{study.bridge.span_scaling.mode}", band))
    return rows


def _two_axis_settlement(study: StudyFile, progress, axis_key: str, axis_label: str,
                         cell_kwargs: Callable[[float], dict]) -> StudyResult:
    t0 = time.perf_counter()
    xs = list(getattr(study.grid, axis_key))
    settl = list(study.grid.settlements_m)
    cells = _run_grid(study, [((x, d), {"settlement_m": d, **cell_kwargs(x),
                                        "params": {axis_key: x, "settlement_m": d}})
                              for d in settl for x in xs], progress)
    any_cell = next(iter(cells.values()))
    panels = [CurvePanel(f"daf_vs_{axis_key}", f"DAF vs {axis_label} per approach settlement",
                         axis_label, "DAF",
                         {f"settlement {1000 * d:g} mm": (xs, [cells[(x, d)].daf.mean for x in xs],
                                                          [cells[(x, d)].daf.std for x in xs])
                          for d in settl},
                         _code_lines(xs, any_cell.span_m, any_cell.f1_hz))]
    if len(xs) > 1 and len(settl) > 1:
        panels.insert(0, ContourPanel(f"daf_contour_{axis_key}_settlement",
                                      f"Mean DAF: {axis_label} × approach settlement",
                                      axis_label, "approach settlement (m)", xs, settl,
                                      _grid(cells, xs, settl)))
    return _result(study, [_cell_row(c) for c in cells.values()], panels, [], [], t0)


def axle_spacing_settlement(study: StudyFile, progress=None) -> StudyResult:
    """DAF over axle spacing × approach settlement depth."""
    return _two_axis_settlement(study, progress, "axle_spacings_m", "axle spacing (m)",
                                lambda s: {"vehicle_overrides": {"axle_spacing_m": s}})


def mass_settlement(study: StudyFile, progress=None) -> StudyResult:
    """DAF over vehicle (sprung) mass factor × approach settlement depth."""
    return _two_axis_settlement(study, progress, "mass_factors", "vehicle mass factor (-)",
                                lambda f: {"mass_factor": f})


def model_comparison(study: StudyFile, progress=None) -> StudyResult:
    """Models 1-3 on the same (pre-cambered) road with and without the approach settlement."""
    t0 = time.perf_counter()
    settl = list(study.grid.settlements_m)
    labels = list(study.vehicles)
    rngs = iter(_spawn(np.random.default_rng(study.study.seed), len(labels) * len(settl)))
    tick = _ticker(progress)
    cells = {}
    for label in labels:
        for d in settl:
            cells[(label, d)] = run_cell(study, next(rngs), vehicle_spec=study.vehicles[label],
                                         settlement_m=d, keep_response=True,
                                         params={"vehicle": label, "settlement_m": d})
            tick()
    any_cell = next(iter(cells.values()))
    panels = [CurvePanel("daf_vs_settlement", "DAF vs approach settlement per vehicle model",
                         "approach settlement (m)", "DAF",
                         {lab: (settl, [cells[(lab, d)].daf.mean for d in settl],
                                [cells[(lab, d)].daf.std for d in settl]) for lab in labels},
                         _code_lines(settl, any_cell.span_m, any_cell.f1_hz))]
    for d in settl:
        series = {}
        for lab in labels:
            r = cells[(lab, d)].response
            st = ensemble_statistics(r.disp_m[:, :, -2], r.time_s, ["L/2"])
            series[lab] = _band(st)
        panels.append(BandPanel(f"midspan_deflection_settlement_{1000 * d:g}mm",
                                f"Midspan deflection, settlement {1000 * d:g} mm: mean ± std",
                                "deflection (m, down +)", series))
    rows = []
    for (lab, d), c in cells.items():
        row = _cell_row(c)
        r = c.response
        row["midspan_peak_mean_m"] = float(r.disp_m[:, r.time_s >= 0, -2].max(axis=1).mean())
        rows.append(row)
    acceptance = []
    d0, d1 = min(settl), max(settl)
    if d1 > d0:
        for lab in labels:
            base = cells[(lab, d0)].dynamic_peak_mean
            inc = 100.0 * (cells[(lab, d1)].dynamic_peak_mean - base) / base
            is_m3 = study.vehicles[lab].type == "model3"
            acceptance.append(_acceptance_row(
                f"{lab} ({study.vehicles[lab].type}): peak bridge response, settlement "
                f"{1000 * d0:g} -> {1000 * d1:g} mm",
                "rises about 17 % (Model-3)" if is_m3 else "(no seed value)", [inc],
                f"camber {study.road.camber_rise_m} m; class {study.road.class_}; "
                f"{study.study.samples} samples", (17.0, 17.0) if is_m3 else None))
    notes = [("The settlement is a full-cosine dip of depth d over road.settlement_length_m "
             "ending at the entrance (smooth, no step); the seed's settlement shape and length "
             "are not in its summary, and the increase depends on them through the ratio of "
             "the dip's passage frequency (speed / length) to the body bounce frequency.")]
    return _result(study, rows, panels, acceptance, notes, t0)


def _modes_sweep(study: StudyFile, key: str, values, cell_kwargs: Callable[[int], dict],
                 figure: tuple[str, str, str], tick):
    """Cells over a mode count, each on the same road samples (the same generator seed), so
    only the modes differ. Returns (table rows, curve panel, notes)."""
    cells = []
    for n in values:
        cells.append(run_cell(study, np.random.default_rng(study.study.seed),
                              params={key: n}, **cell_kwargs(n)))
        tick()
    name, title, axis_label = figure
    panel = CurvePanel(name, title, axis_label, "DAF",
                       {"DAF": (values, [c.daf.mean for c in cells],
                                [c.daf.std for c in cells])})
    notes = [f"{axis_label} {n}: DAF {c.daf.mean:.4f}" for n, c in zip(values, cells)]
    return [_cell_row(c) for c in cells], panel, notes


def convergence(study: StudyFile, progress=None) -> StudyResult:
    """DAF vs number of bridge modes (and of Model-2 body modes); same roughness per cell."""
    t0 = time.perf_counter()
    g = study.grid
    tick = _ticker(progress)
    rows, panel, notes = _modes_sweep(study, "bridge_modes", list(g.bridge_modes),
                                      lambda n: {"n_modes": n},
                                      ("daf_vs_bridge_modes", "DAF vs number of bridge modes",
                                       "bridge modes"), tick)
    panels = [panel]
    if g.vehicle_body_modes:
        more, panel, more_notes = _modes_sweep(
            study, "vehicle_body_modes", list(g.vehicle_body_modes),
            lambda n: {"vehicle_overrides": {"body_modes": n}},
            ("daf_vs_vehicle_modes", "DAF vs Model-2 body bending modes", "vehicle body modes"),
            tick)
        rows, notes = rows + more, notes + more_notes
        panels.append(panel)
    return _result(study, rows, panels, [], notes, t0)


RUNNERS = {"response_statistics": response_statistics, "roughness_speed": roughness_speed,
           "span_speed": span_speed, "axle_spacing_settlement": axle_spacing_settlement,
           "mass_settlement": mass_settlement, "model_comparison": model_comparison,
           "convergence": convergence}


def n_cells(study: StudyFile) -> int:
    """Number of Monte Carlo cells a study runs (for the progress bar)."""
    g, t = study.grid, study.study.type
    sizes = {"response_statistics": 1,
             "roughness_speed": len(g.speeds_kmh or []) * len(g.classes or []),
             "span_speed": len(g.speeds_kmh or []) * len(g.spans_m or []),
             "axle_spacing_settlement": len(g.axle_spacings_m or []) * len(g.settlements_m or []),
             "mass_settlement": len(g.mass_factors or []) * len(g.settlements_m or []),
             "model_comparison": len(study.vehicles or {}) * len(g.settlements_m or []),
             "convergence": len(g.bridge_modes or []) + len(g.vehicle_body_modes or [])}
    return sizes[t]


def run_study(study: StudyFile, progress=None) -> StudyResult:
    """Run the study named by ``study.study.type``; ``progress``
    (:class:`fe_update.progress.Progress`) hears one stage with a unit per cell."""
    if study.study.type not in RUNNERS:
        raise InputError(f"study.type = {study.study.type!r}: expected one of {list(RUNNERS)}")
    progress = progress or NO_PROGRESS
    progress.stage(f"daf {study.study.type}", total=n_cells(study))
    return RUNNERS[study.study.type](study, progress)
