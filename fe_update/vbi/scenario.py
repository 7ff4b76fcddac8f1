"""Scenario file (TOML) for ``fe-update simulate``: schema, loading and building the run.

Contract: shared/spec/vbi-scenario.md; every further key is documented in
docs/vbi-scenario-keys.md. All tables forbid unknown keys; ranges are declared here only.
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from fe_update.conventions import GRAVITY_M_S2
from fe_update.errors import InputError
from fe_update.vbi import profile as prof
from fe_update.vbi import vehicles as vh
from fe_update.vbi.bridge import ModalBridge, beam_bridge, fe_bridge
from fe_update.vbi.solver import VBIStepper, default_time_step

Pos = Annotated[float, Field(gt=0)]
NonNeg = Annotated[float, Field(ge=0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class BridgeSpec(_Strict):
    type: Literal["beam", "fe"] | None = None
    span_m: Pos | None = None
    spans_m: list[Pos] | None = None
    EI_Nm2: Pos | None = None
    mass_kg_m: Pos | None = None
    modes: Annotated[int, Field(ge=1, le=200)] = 10
    damping_ratio: Annotated[float, Field(ge=0, lt=1)] | None = None
    GJ_Nm2: Pos | None = None
    polar_mass_kg_m: Pos | None = None
    torsion_modes: Annotated[int, Field(ge=0, le=50)] = 0
    model: str | None = None

    @model_validator(mode="after")
    def _one_kind(self):
        if self.model is not None:
            beam_keys = [
                k
                for k in ("span_m", "spans_m", "EI_Nm2", "mass_kg_m", "GJ_Nm2", "polar_mass_kg_m")
                if getattr(self, k) is not None
            ]
            if beam_keys or self.type == "beam":
                raise ValueError(
                    f"bridge.model is given together with beam keys "
                    f"{beam_keys or ['type = beam']}; use one or the other"
                )
        else:
            if self.type == "fe":
                raise ValueError("bridge.type = 'fe' needs bridge.model = 'path/to/model.toml'")
            missing = [k for k in ("EI_Nm2", "mass_kg_m") if getattr(self, k) is None]
            if (self.span_m is None) == (self.spans_m is None):
                missing.append("span_m or spans_m (exactly one)")
            if missing:
                raise ValueError(f"beam bridge needs {', '.join(missing)}")
        return self


class _VehicleBase(_Strict):
    speed_kmh: Pos
    lane_y_m: float = 0.0
    direction: Literal[1, -1] = 1


class MovingForceSpec(_VehicleBase):
    type: Literal["moving_force"]
    mass_kg: Pos | None = None
    force_N: Pos | None = None
    axle_loads_N: list[Pos] | None = None
    axle_spacings_m: list[Pos] = []
    track_width_m: NonNeg = 0.0

    @model_validator(mode="after")
    def _one_load(self):
        given = [k for k in ("mass_kg", "force_N", "axle_loads_N") if getattr(self, k)]
        if len(given) != 1:
            raise ValueError(
                f"moving_force needs exactly one of mass_kg, force_N, axle_loads_N;"
                f" got {given or 'none'}"
            )
        n_axles = len(self.axle_loads_N) if self.axle_loads_N else 1
        if len(self.axle_spacings_m) != n_axles - 1:
            raise ValueError(
                f"axle_spacings_m has {len(self.axle_spacings_m)} entries; "
                f"expected {n_axles - 1} for {n_axles} axles"
            )
        return self


class SprungMassSpec(_VehicleBase):
    type: Literal["sprung_mass"]
    mass_kg: Pos
    stiffness_N_m: Pos
    damping_Ns_m: NonNeg = 0.0
    track_width_m: NonNeg = 0.0


class Model1Spec(_VehicleBase):
    type: Literal["model1"]
    axle_spacing_m: Pos
    track_width_m: NonNeg = 0.0
    front_sprung_mass_kg: Pos
    front_unsprung_mass_kg: Pos
    front_suspension_N_m: Pos
    front_suspension_damping_Ns_m: NonNeg
    front_tyre_N_m: Pos
    front_tyre_damping_Ns_m: NonNeg = 0.0
    rear_sprung_mass_kg: Pos
    rear_unsprung_mass_kg: Pos
    rear_suspension_N_m: Pos
    rear_suspension_damping_Ns_m: NonNeg
    rear_tyre_N_m: Pos
    rear_tyre_damping_Ns_m: NonNeg = 0.0


class Model2Spec(_VehicleBase):
    type: Literal["model2"]
    body_length_m: Pos
    body_mass_kg_m: Pos
    body_EI_Nm2: Pos
    body_modes: Annotated[int, Field(ge=0, le=5)] = 2
    body_damping_ratio: Annotated[float, Field(ge=0, lt=1)] = 0.0
    front_axle_from_body_front_m: NonNeg
    axle_spacing_m: Pos
    track_width_m: NonNeg = 0.0
    front_unsprung_mass_kg: Pos
    front_suspension_N_m: Pos
    front_suspension_damping_Ns_m: NonNeg
    front_tyre_N_m: Pos
    front_tyre_damping_Ns_m: NonNeg = 0.0
    rear_unsprung_mass_kg: Pos
    rear_suspension_N_m: Pos
    rear_suspension_damping_Ns_m: NonNeg
    rear_tyre_N_m: Pos
    rear_tyre_damping_Ns_m: NonNeg = 0.0


def _corner_fields():
    fields = {}
    for c in vh.MODEL3_CORNERS:
        fields[f"{c}_unsprung_mass_kg"] = (Pos, ...)
        fields[f"{c}_suspension_N_m"] = (Pos, ...)
        fields[f"{c}_suspension_damping_Ns_m"] = (NonNeg, ...)
        fields[f"{c}_tyre_N_m"] = (Pos, ...)
        fields[f"{c}_tyre_damping_Ns_m"] = (NonNeg, 0.0)
    return fields


class _Model3Rigid(_VehicleBase):
    type: Literal["model3"]
    sprung_mass_kg: Pos
    pitch_inertia_kg_m2: Pos
    roll_inertia_kg_m2: Pos
    front_axle_to_cg_m: NonNeg
    axle_spacing_m: Pos
    track_width_m: Pos
    body_modes: Annotated[int, Field(ge=0, le=5)] = 0
    body_length_m: Pos | None = None
    body_mass_kg_m: Pos | None = None
    body_EI_Nm2: Pos | None = None
    body_damping_ratio: Annotated[float, Field(ge=0, lt=1)] = 0.0
    front_axle_from_body_front_m: NonNeg | None = None


def _make_model3():
    from pydantic import create_model

    return create_model("Model3Spec", __base__=_Model3Rigid, **_corner_fields())


Model3Spec = _make_model3()

VehicleSpec = Annotated[
    MovingForceSpec | SprungMassSpec | Model1Spec | Model2Spec | Model3Spec,
    Field(discriminator="type"),
]


class BumpSpec(_Strict):
    position_m: float
    height_m: float
    length_m: Pos


class RoadSpec(_Strict):
    profile: Literal["smooth", "iso8608", "measured"] = "smooth"
    workbook: str | None = None
    class_: Literal["A", "B", "C", "D", "E", "F", "G", "H"] | None = Field(None, alias="class")
    seed: int | None = None
    samples: Annotated[int, Field(ge=1, le=100000)] = 1
    band_cycles_m: tuple[Pos, Pos] = (0.01, 10.0)
    dx_m: Pos = 0.02
    tracks: Literal["same", "independent"] = "same"
    contact_length_m: NonNeg = 0.0
    camber_rise_m: float = 0.0
    settlement_depth_m: NonNeg = 0.0
    settlement_length_m: NonNeg = 0.0
    bumps: list[BumpSpec] = []
    approach_m: NonNeg | None = None

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    @model_validator(mode="after")
    def _class_needed(self):
        if self.profile == "iso8608" and self.class_ is None:
            raise ValueError("road.profile = 'iso8608' needs road.class = 'A'..'H'")
        if self.profile == "smooth" and self.class_ is not None:
            raise ValueError(
                "road.class is given but road.profile = 'smooth'; set profile = 'iso8608'"
            )
        if (self.profile == "measured") != (self.workbook is not None):
            raise ValueError(
                "road.profile = 'measured' and road.workbook = 'field.xlsx' (its profile sheet) "
                "go together"
            )
        if (self.settlement_depth_m > 0) != (self.settlement_length_m > 0):
            raise ValueError("road.settlement_depth_m and road.settlement_length_m go together")
        return self


class OutputSpec(_Strict):
    stations_m: list[float | int] = Field(min_length=1)
    stations_y_m: list[float] | None = None
    free_vibration_s: NonNeg = 0.0
    plots: bool = True

    @model_validator(mode="after")
    def _y_len(self):
        if self.stations_y_m is not None and len(self.stations_y_m) != len(self.stations_m):
            raise ValueError(
                f"output.stations_y_m has {len(self.stations_y_m)} entries; "
                f"expected {len(self.stations_m)} (one per station)"
            )
        return self


class SolverSpec(_Strict):
    dt_s: Pos | None = None


class Scenario(_Strict):
    bridge: BridgeSpec
    vehicle: VehicleSpec
    road: RoadSpec = RoadSpec()
    output: OutputSpec
    solver: SolverSpec = SolverSpec()


def _fmt_loc(loc) -> str:
    return ".".join(
        str(p)
        for p in loc
        if not (
            isinstance(p, str)
            and p in {"moving_force", "sprung_mass", "model1", "model2", "model3"}
        )
    )


def _resolve(path: str, base_dir: Path, key: str) -> Path:
    for cand in (base_dir / path, Path(path)):
        if cand.is_file():
            return cand
    raise InputError(
        f"{key} = {path!r}: file not found (relative to {base_dir} or the working directory)"
    )


def parse_scenario(data: dict, source: str = "scenario", base_dir: Path = Path(".")) -> Scenario:
    """Validate a scenario dict (merging ``vehicle.file`` first); InputError on bad keys."""
    data = dict(data)
    veh = data.get("vehicle")
    if isinstance(veh, dict) and "file" in veh:
        vpath = _resolve(str(veh["file"]), base_dir, f"{source}: vehicle.file")
        with open(vpath, "rb") as fh:
            try:
                vdata = tomllib.load(fh)
            except tomllib.TOMLDecodeError as exc:
                raise InputError(f"{vpath}: not valid TOML: {exc}") from exc
        vdata = vdata.get("vehicle", vdata)
        merged = {**vdata, **{k: v for k, v in veh.items() if k != "file"}}
        data["vehicle"] = merged
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")
        err = errors[0]
        loc = _fmt_loc(err["loc"])
        got = err.get("input")
        got_txt = "" if isinstance(got, dict) else f" (got {got!r})"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            missing = [
                _fmt_loc(e["loc"]).rsplit(".", 1)[-1] for e in errors if e["type"] == "missing"
            ]
            close = difflib.get_close_matches(str(err["loc"][-1]), missing, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            msg = f"unknown key; {hint}see docs/vbi-scenario-keys.md"
        raise InputError(f"{source}: {loc}: {msg}{got_txt}") from None


def load_scenario(path) -> Scenario:
    """Read and validate a scenario TOML file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"scenario file {path}: not found")
    with open(path, "rb") as fh:
        try:
            data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"{path}: not valid TOML: {exc}") from exc
    return parse_scenario(data, str(path), path.parent)


def build_bridge(spec: BridgeSpec, base_dir: Path, source: str = "scenario") -> ModalBridge:
    """ModalBridge from the [bridge] table."""
    if spec.model is not None:
        from fe_update.model import load_model

        model = load_model(_resolve(spec.model, base_dir, f"{source}: bridge.model"))
        return fe_bridge(model, spec.modes, spec.damping_ratio)
    return beam_bridge(
        spec.span_m,
        spec.EI_Nm2,
        spec.mass_kg_m,
        spec.modes,
        spec.damping_ratio or 0.0,
        spans_m=spec.spans_m,
        GJ_Nm2=spec.GJ_Nm2,
        polar_mass_kg_m=spec.polar_mass_kg_m,
        n_torsion_modes=spec.torsion_modes,
    )


_COMMON = {"type", "speed_kmh", "lane_y_m", "direction"}


def build_vehicle(spec) -> vh.VehicleModel:
    """VehicleModel (n_batch = 1) from the [vehicle] table."""
    p = {k: v for k, v in spec.model_dump().items() if k not in _COMMON}
    if spec.type == "moving_force":
        loads = p["axle_loads_N"] or [p["force_N"] or p["mass_kg"] * GRAVITY_M_S2]
        offsets = np.concatenate([[0.0], np.cumsum(p["axle_spacings_m"])])
        return vh.moving_forces(np.asarray(loads, float)[None], offsets, p["track_width_m"])
    return vh.BUILDERS[spec.type](**p)


def _measured_tracks(workbook: str, base_dir: Path, x: np.ndarray):
    """Left/right elevations (1, n_x) m from the workbook's ``profile`` sheet on the grid x
    (centreline elevation where a wheel-path column is absent; end values held outside)."""
    from fe_update.workbook import read_workbook

    path = _resolve(workbook, base_dir, "road.workbook")
    p = read_workbook(path).profile
    if p is None:
        raise InputError(f"road.workbook = {workbook!r}: the workbook has no 'profile' sheet")
    tracks = []
    for side in (p.left_mm, p.right_mm):
        mm = p.elevation_mm if side is None else side
        tracks.append(np.interp(x, p.chainage_m, np.asarray(mm, float) * 1e-3)[None])
    return tracks


def build_road(
    scn: Scenario,
    bridge: ModalBridge,
    vehicle: vh.VehicleModel,
    rng: np.random.Generator,
    n_samples: int,
    base_dir: Path = Path("."),
) -> tuple[prof.RoadProfile, float]:
    """Road profile batch and the run-up length (m) for a scenario."""
    r = scn.road
    run_up = (
        r.approach_m
        if r.approach_m is not None
        else (r.settlement_length_m + 5.0 if r.settlement_length_m > 0 else 0.0)
    )
    direction = scn.vehicle.direction
    L = bridge.length_m
    margin = run_up + vehicle.length_m + 1.0
    # grid on integer multiples of dx so that x = 0 (the entrance) is a grid point
    x = r.dx_m * np.arange(np.floor(-margin / r.dx_m), np.ceil((L + margin) / r.dx_m) + 1)
    # travel coordinate s: distance past the entrance along the direction of travel
    s = x if direction == 1 else L - x
    mean = np.zeros_like(x)
    if r.camber_rise_m:
        spans = scn.bridge.spans_m or [scn.bridge.span_m or L]
        mean += prof.camber(x, spans, r.camber_rise_m)
    if r.settlement_depth_m > 0:
        mean += prof.settlement(s, r.settlement_depth_m, r.settlement_length_m)
    for bmp in r.bumps:
        mean += prof.bump(x, bmp.position_m, bmp.height_m, bmp.length_m)
    left = right = None
    if r.profile == "iso8608":
        left = prof.iso8608_profiles(x, r.class_, rng, n_samples, r.band_cycles_m)
        if r.tracks == "independent":
            right = prof.iso8608_profiles(x, r.class_, rng, n_samples, r.band_cycles_m)
    elif r.profile == "measured":
        left, right = _measured_tracks(r.workbook, base_dir, x)
        n_samples = 1
    else:
        n_samples = 1
    road = prof.build_road(
        x, mean, left, right, n_samples if left is not None else 1, r.contact_length_m
    )
    return road, run_up


@dataclass(frozen=True)
class ScenarioRun:
    """Everything needed to run a scenario: the validated file and the built stepper."""

    scenario: Scenario
    stepper: VBIStepper
    station_labels: tuple[str, ...]


def prepare(path, seed: int | None = None, samples: int | None = None) -> ScenarioRun:
    """Load a scenario and build its stepper (batch over roughness samples)."""
    path = Path(path)
    scn = load_scenario(path)
    bridge = build_bridge(scn.bridge, path.parent, str(path))
    vehicle = build_vehicle(scn.vehicle)
    n = samples if samples is not None else scn.road.samples
    if scn.road.profile != "iso8608":
        n = 1
    rng = np.random.default_rng(seed if seed is not None else scn.road.seed)
    road, run_up = build_road(scn, bridge, vehicle, rng, n, path.parent)
    if road.n_batch > 1:
        vehicle = vehicle.take(np.zeros(road.n_batch, int))
    speed = scn.vehicle.speed_kmh / 3.6
    n_max = scn.road.band_cycles_m[1] if scn.road.profile == "iso8608" else None
    dt = scn.solver.dt_s or default_time_step(bridge, vehicle, speed, n_max)
    ys = scn.output.stations_y_m or [0.0] * len(scn.output.stations_m)
    for xs in scn.output.stations_m:
        if not 0 <= xs <= bridge.length_m:
            raise InputError(
                f"{path}: output.stations_m: station {xs} is off the bridge; "
                f"expected 0..{bridge.length_m} m"
            )
    stations = np.column_stack([np.asarray(scn.output.stations_m, float), ys])
    stepper = VBIStepper(
        bridge,
        vehicle,
        road,
        speed,
        scn.vehicle.lane_y_m,
        scn.vehicle.direction,
        dt,
        stations,
        run_up,
        scn.output.free_vibration_s,
    )
    return ScenarioRun(scn, stepper, tuple(str(s) for s in scn.output.stations_m))
