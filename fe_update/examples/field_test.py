"""A synthetic field test of a "true" bridge, with the truth kept beside it.

The true bridge is a model file with stated parameter changes (e.g. deck E -12 %, girder E
+8 %). On a mesh twice as fine as the model file's, with all its modes below a cut-off, it
gives:

* the ambient record: traffic crossing the deck, measured through a data logger (gain errors,
  anti-alias filter, noise): :mod:`fe_update.examples.ambient`, independent of the model the
  updating starts from;
* the ``modes`` sheet: the modes a vertical sensor array can see, "identified elsewhere";
* truck runs: passages of a true truck over a true road profile, by the independent chain of
  :mod:`fe_update.examples.independent_runs` (direct FE integration of the fine mesh, the
  truck by DOP853, a logger's FIR), and the surveyed ``profile`` sheet.

Nothing here touches files: :func:`make_field_test` returns a
:class:`~fe_update.workbook.FieldWorkbook` and a truth dictionary; ``tools/make_example_data.py``
writes them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fe_update.examples.ambient import AmbientSpec, simulate_traffic_ambient
from fe_update.model import BridgeModel, get_value, with_values
from fe_update.workbook import FieldWorkbook, MeasuredModes, Record, Sensor, TestInfo

#: mode families a vertical accelerometer array sees (the others move the deck in its plane)
VISIBLE_FAMILIES = ("vertical bending", "torsion")


@dataclass(frozen=True)
class ExampleSpec:
    """What the synthetic field test is made of.

    ``changes`` are multiplicative factors on dotted model keys (true = nominal x factor).
    Sensors sit on every girder line at the span fractions ``sensor_fractions`` of each span.
    ``ambient`` defines the independent ambient record (its rate, length and noise are the
    record's; ``fs_hz`` and ``noise_ratio`` here are those of the truck runs).
    """

    changes: dict[str, float]
    fs_hz: float = 100.0
    noise_ratio: float = 0.05
    n_sheet_modes: int = 8
    ambient: AmbientSpec = field(default_factory=AmbientSpec)
    sensor_fractions: tuple[float, ...] = (0.25, 0.5, 0.75)
    date: str = "2026-11-12"
    seed: int = 20261112
    runs: tuple = field(default_factory=tuple)


def sensor_layout(model: BridgeModel, fractions) -> tuple[Sensor, ...]:
    """Accelerometers on each girder line at the given fractions of each span (ids G<i>-S<k>)."""
    sensors = []
    x0 = 0.0
    for span_index, span in enumerate(model.geometry.spans_m):
        for frac in fractions:
            for gi, y in enumerate(model.geometry.girder_y):
                sid = f"G{gi + 1}-{span_index + 1}{round(frac * 100):02d}"
                sensors.append(Sensor(sensor_id=sid, x_m=x0 + frac * span, y_m=float(y)))
        x0 += span
    return tuple(sensors)


def true_model(model: BridgeModel, changes: dict[str, float]) -> BridgeModel:
    """The nominal model with each dotted key multiplied by its factor."""
    return with_values(model, {k: get_value(model, k) * f for k, f in changes.items()})


#: the ambient record's own random stream (spawned from the example's seed), so that the
#: ambient record and the truck runs do not depend on each other's random draws
AMBIENT_STREAM = 1


#: draws of the former white-noise ambient record (40 load points, 300 s at 100 Hz)
FORMER_LOAD_POINTS = 40
FORMER_SAMPLES = 30_000


def skip_former_ambient_draws(rng: np.random.Generator, n_sensors: int) -> None:
    """Advance ``rng`` past what the former ambient generator drew from the example's stream
    (load-point x and y, the point loads, the sensor noise), so that the truck runs, drawn
    next from the same stream, are exactly those shipped before the ambient record moved to
    its own stream."""
    rng.random(FORMER_LOAD_POINTS)
    rng.random(FORMER_LOAD_POINTS)
    rng.standard_normal((FORMER_SAMPLES, FORMER_LOAD_POINTS))
    rng.standard_normal((FORMER_SAMPLES, n_sensors))


def make_ambient(true: BridgeModel, sensors, spec: ExampleSpec):
    """Ambient record of the true bridge. Returns (Record, AmbientTruth)."""
    rng = np.random.default_rng([spec.seed, AMBIENT_STREAM])
    xy = np.array([[s.x_m, s.y_m] for s in sensors])
    time_s, acc, truth = simulate_traffic_ambient(true, xy, spec.ambient, rng)
    record = Record(sheet="ambient", time_s=time_s, data=acc,
                    sensor_ids=tuple(s.sensor_id for s in sensors),
                    sampling_rate_hz=spec.ambient.fs_hz)
    return record, truth


def visible_modes(modes, shapes: np.ndarray, n: int) -> np.ndarray:
    """Indices of the first ``n`` modes of a family vertical sensors see."""
    keep = [i for i, d in enumerate(modes.descriptions) if d.startswith(VISIBLE_FAMILIES)]
    return np.array(keep[:n], dtype=int)


def _unit_max(shapes: np.ndarray) -> np.ndarray:
    idx = np.argmax(np.abs(shapes), axis=1)
    peak = shapes[np.arange(shapes.shape[0]), idx]
    return shapes / peak[:, None]


def make_field_test(model: BridgeModel, spec: ExampleSpec, run_maker=None):
    """Build the synthetic workbook and its truth.

    Args:
        model: the nominal bridge model (the one the engineer would start updating from).
        spec: the example's definition (true changes, record, noise).
        run_maker: optional callable ``(true_model, sensors, spec, rng) -> (runs, vehicles,
            profile, truth_runs)`` adding truck passages (see ``tools/make_example_data.py``).

    Returns:
        (FieldWorkbook, truth dict). The truth holds the true parameter values, the true
        frequencies and shapes at the sensors, and what each sheet was made from.
    """
    rng = np.random.default_rng(spec.seed)
    true = true_model(model, spec.changes)
    sensors = sensor_layout(model, spec.sensor_fractions)
    ambient, amb = make_ambient(true, sensors, spec)
    skip_former_ambient_draws(rng, len(sensors))
    modes, shapes = amb.modes, amb.shapes_at_sensors
    vis = visible_modes(modes, shapes, spec.n_sheet_modes)
    sheet_modes = MeasuredModes(
        frequencies_hz=np.round(modes.frequencies_hz[vis], 4),
        damping_ratios=np.round(amb.damping_ratios[vis], 5),
        shapes=np.round(_unit_max(shapes[vis]), 5),
        sensor_ids=tuple(s.sensor_id for s in sensors),
        mode_numbers=tuple(range(1, vis.size + 1)),
    )
    runs, vehicles, profile, truth_runs = ((), {}, None, None)
    if run_maker is not None:
        runs, vehicles, profile, truth_runs = run_maker(true, sensors, spec, rng)
    info = TestInfo(bridge=model.name, date=spec.date, sampling_rate_hz=spec.fs_hz,
                    acceleration_unit="m/s2")
    wb = FieldWorkbook(path="", test_info=info, sensors=sensors, ambient=ambient,
                       modes=sheet_modes, runs=runs, vehicles=vehicles, profile=profile)
    keys = [p.key for p in model.update.parameters] if model.update else []
    truth = {
        "model": model.name,
        "changes_factor": dict(spec.changes),
        "true_values": {k: get_value(true, k) for k in sorted(set(keys) | set(spec.changes))},
        "nominal_values": {k: get_value(model, k)
                           for k in sorted(set(keys) | set(spec.changes))},
        "modes": {
            "frequencies_hz": modes.frequencies_hz.tolist(),
            "descriptions": list(modes.descriptions),
            "damping_ratio": true.damping.ratio,
            "damping_ratios": amb.damping_ratios.tolist(),
            "sensor_ids": [s.sensor_id for s in sensors],
            "shapes_at_sensors": shapes.tolist(),
            "visible_indices": vis.tolist(),
        },
        "ambient": {"fs_hz": spec.ambient.fs_hz, "duration_s": spec.ambient.duration_s,
                    "noise_ratio": spec.ambient.noise_ratio, "seed": [spec.seed, AMBIENT_STREAM],
                    **amb.to_json()},
        "modes_sheet": "true modes (finer mesh) of the classes vertical sensors see, unit-max "
                       "shapes",
    }
    if truth_runs is not None:
        truth["runs"] = truth_runs
    return wb, truth
