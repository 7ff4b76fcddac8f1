"""Scenario files (TOML) of ``fe-update simulate``: the file schema, loading and the run setup.

Contract: shared/spec/vbi-scenario.md; every further key is documented in
docs/vbi-scenario-keys.md. The tables are the shared specs of :mod:`fe_update.scenario.specs`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import model_validator

from fe_update.conventions import kmh_to_m_s
from fe_update.errors import InputError
from fe_update.scenario.build import (
    bridge_model,
    bridge_spans,
    build_bridge,
    build_road,
    build_vehicle,
    resolve_path,
    time_step,
)
from fe_update.scenario.specs import BridgeSpec, OutputSpec, RoadSpec, SolverSpec, VehicleSpec
from fe_update.validation import StrictModel, load_toml, validate
from fe_update.vbi.solver import VBIStepper

DOC = "docs/vbi-scenario-keys.md"


class Scenario(StrictModel):
    bridge: BridgeSpec
    vehicle: VehicleSpec
    road: RoadSpec = RoadSpec()
    output: OutputSpec
    solver: SolverSpec = SolverSpec()

    @model_validator(mode="after")
    def _speed_given(self):
        if self.vehicle.speed_kmh is None:
            raise ValueError("vehicle.speed_kmh: required (km/h, > 0)")
        return self


def _merge_vehicle_file(data: dict, source: str, base_dir: Path) -> dict:
    """The scenario with ``vehicle.file``'s keys merged under the scenario's own."""
    veh = data.get("vehicle")
    if not (isinstance(veh, dict) and "file" in veh):
        return data
    vpath = resolve_path(str(veh["file"]), base_dir, f"{source}: vehicle.file")
    vdata = load_toml(vpath, "vehicle file")
    inner = vdata.get("vehicle", vdata)
    if not isinstance(inner, dict):
        raise InputError(f"{vpath}: 'vehicle' is {inner!r}; expected a table of vehicle keys")
    return {**data, "vehicle": {**inner, **{k: v for k, v in veh.items() if k != "file"}}}


def parse_scenario(data: dict, source: str = "scenario", base_dir: Path = Path(".")) -> Scenario:
    """Validate a scenario dict (merging ``vehicle.file`` first); InputError on bad keys."""
    return validate(Scenario, _merge_vehicle_file(dict(data), source, base_dir), source, DOC)


def load_scenario(path) -> Scenario:
    """Read and validate a scenario TOML file."""
    path = Path(path)
    return parse_scenario(load_toml(path, "scenario file"), str(path), path.parent)


@dataclass(frozen=True)
class ScenarioRun:
    """Everything needed to run a scenario: the validated file and the built stepper."""

    scenario: Scenario
    stepper: VBIStepper
    station_labels: tuple[str, ...]


def _stations(scn: Scenario, length_m: float, source: str) -> np.ndarray:
    """Output points (n_stations, 2) x, y (m), each on the deck."""
    for xs in scn.output.stations_m:
        if not 0 <= xs <= length_m:
            raise InputError(f"{source}: output.stations_m: station {xs} is off the bridge; "
                             f"expected 0..{length_m} m")
    ys = scn.output.stations_y_m or [0.0] * len(scn.output.stations_m)
    return np.column_stack([np.asarray(scn.output.stations_m, float), ys])


def prepare(path, seed: int | None = None, samples: int | None = None) -> ScenarioRun:
    """Load a scenario and build its stepper (batch over roughness samples)."""
    path = Path(path)
    scn = load_scenario(path)
    model = bridge_model(scn.bridge, path.parent, str(path)) if scn.bridge.is_fe else None
    bridge = build_bridge(scn.bridge, path.parent, str(path), model=model)
    vehicle = build_vehicle(scn.vehicle)
    n = samples if samples is not None else scn.road.samples
    rng = np.random.default_rng(seed if seed is not None else scn.road.seed)
    road, run_up = build_road(scn.road, bridge.length_m, bridge_spans(scn.bridge, model),
                              vehicle.length_m, rng, n if scn.road.rough else 1,
                              scn.vehicle.direction, path.parent)
    if road.n_batch > 1:
        vehicle = vehicle.take(np.zeros(road.n_batch, int))
    speed = kmh_to_m_s(scn.vehicle.speed_kmh)
    stepper = VBIStepper(bridge, vehicle, road, speed, scn.vehicle.lane_y_m,
                         scn.vehicle.direction, time_step(scn.solver, scn.road, bridge, vehicle,
                                                          speed),
                         _stations(scn, bridge.length_m, str(path)), run_up,
                         scn.output.free_vibration_s)
    return ScenarioRun(scn, stepper, tuple(str(s) for s in scn.output.stations_m))
