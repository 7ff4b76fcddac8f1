"""Truck passages of the synthetic field test: a "true" Model-1 truck on a "true" road.

Each run is simulated with the VBI solver on the true bridge's FE modes
(:func:`fe_update.identify.synthetic.simulate_run_record`), with sensor noise as a fraction
of each channel's RMS while the truck is on the bridge. The road the truck drove over is an
ISO 8608 class-A profile plus a parabolic pre-camber; it is written to the ``profile`` sheet
as a total-station survey would give it (centreline, every 0.1 m, 0.1 mm resolution).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fe_update.conventions import GRAVITY_M_S2
from fe_update.identify.synthetic import simulate_run_record
from fe_update.identify.vehicle_params import TRUCK_DEFAULTS
from fe_update.vbi.bridge import fe_bridge
from fe_update.vbi.profile import build_road, camber, iso8608_profiles
from fe_update.workbook import Profile, Record, Run, Vehicle

#: factors of the true truck's suspension on the identifier's nominal two-axle truck: what the
#: particle filter has to find (the workbook tells it only the static axle loads and geometry)
TRUE_FACTORS = {
    "front_suspension_N_m": 1.15,
    "rear_suspension_N_m": 0.85,
    "front_suspension_damping_Ns_m": 1.2,
    "rear_suspension_damping_Ns_m": 0.85,
}

#: the true test truck (Model-1 keys of shared/spec/vbi-scenario.md), ~18.9 t gross; tyres and
#: unsprung masses are the identifier's typical values (it holds them fixed)
TRUE_TRUCK = {
    "type": "model1",
    "front_sprung_mass_kg": 5600.0,
    "front_unsprung_mass_kg": TRUCK_DEFAULTS["front_unsprung_mass_kg"],
    "rear_sprung_mass_kg": 11400.0,
    "rear_unsprung_mass_kg": TRUCK_DEFAULTS["rear_unsprung_mass_kg"],
    "front_tyre_N_m": TRUCK_DEFAULTS["front_tyre_N_m"],
    "rear_tyre_N_m": TRUCK_DEFAULTS["rear_tyre_N_m"],
    **{k: TRUCK_DEFAULTS[k] * f for k, f in TRUE_FACTORS.items()},
    "axle_spacing_m": 4.5,
    "track_width_m": 2.0,
}


@dataclass(frozen=True)
class RunSpec:
    run_id: str
    speed_kmh: float
    lane_y_m: float
    direction: int
    entry_time_s: float = 2.0


#: two speeds and two lanes (the -x lane is driven towards -x, as on a two-way bridge)
EXAMPLE_RUNS = (
    RunSpec("R1", 40.0, -1.75, +1),
    RunSpec("R2", 40.0, +1.75, -1),
    RunSpec("R3", 70.0, -1.75, +1),
    RunSpec("R4", 70.0, +1.75, -1),
)

ROAD_CLASS = "A"
CAMBER_RISE_M = 0.015
SURVEY_STEP_M = 0.1
#: roughness band (cycles/m): wavelengths from 0.5 m (a 0.1 m survey resolves them) to 20 m
ROAD_BAND_CYCLES_M = (0.05, 2.0)
APPROACH_M = 30.0
N_MODES = 20


def true_road(length_m: float, spans_m, rng: np.random.Generator):
    """(x grid (n_x,), RoadProfile) of the true road: ISO 8608 class A + pre-camber."""
    x = np.arange(-APPROACH_M, length_m + APPROACH_M + 1e-9, 0.05)
    rough = iso8608_profiles(x, ROAD_CLASS, rng, 1, band=ROAD_BAND_CYCLES_M)
    elevation = rough[0] + camber(x, spans_m, CAMBER_RISE_M)
    return x, elevation, build_road(x, elevation, n_batch=1)


def surveyed_profile(x: np.ndarray, elevation_m: np.ndarray) -> Profile:
    """The profile sheet: the true centreline every SURVEY_STEP_M, rounded to 0.1 mm."""
    chain = np.arange(x[0], x[-1] + 1e-9, SURVEY_STEP_M)
    elev_mm = np.round(np.interp(chain, x, elevation_m) * 1e3, 1)
    return Profile(chainage_m=np.round(chain, 3), elevation_mm=elev_mm)


def static_axle_loads_kN(truck: dict) -> tuple[float, float]:
    """Weighed static axle loads (kN, to 10 N) with the g of the vehicle models."""
    front = (truck["front_sprung_mass_kg"] + truck["front_unsprung_mass_kg"]) * GRAVITY_M_S2
    rear = (truck["rear_sprung_mass_kg"] + truck["rear_unsprung_mass_kg"]) * GRAVITY_M_S2
    return round(front / 1e3, 2), round(rear / 1e3, 2)


def make_truck_runs(true_model, sensors, spec, rng: np.random.Generator,
                    runs=EXAMPLE_RUNS, truck=TRUE_TRUCK):
    """Runs, vehicles, profile and truth for :func:`fe_update.examples.make_field_test`."""
    bridge = fe_bridge(true_model, N_MODES)
    x, elevation, road = true_road(bridge.length_m, true_model.geometry.spans_m, rng)
    xy = np.array([[s.x_m, s.y_m] for s in sensors])
    ids = tuple(s.sensor_id for s in sensors)
    front_kN, rear_kN = static_axle_loads_kN(truck)
    vehicle = Vehicle(vehicle_id="T1", axle_count=2, axle_spacing_m=truck["axle_spacing_m"],
                      track_width_m=truck["track_width_m"], front_axle_load_kN=front_kN,
                      rear_axle_load_kN=rear_kN)
    out = []
    for r in runs:
        time_s, acc = simulate_run_record(bridge, truck, r.speed_kmh, r.lane_y_m, r.direction,
                                          xy, spec.fs_hz, spec.noise_ratio, rng,
                                          r.entry_time_s, road=road, free_vibration_s=3.0)
        record = Record(sheet=f"run_{r.run_id}", time_s=np.round(time_s, 6), data=acc,
                        sensor_ids=ids, sampling_rate_hz=spec.fs_hz)
        out.append(Run(run_id=r.run_id, vehicle_id="T1", speed_kmh=r.speed_kmh,
                       lane_y_m=r.lane_y_m, direction=r.direction, record_sheet=record.sheet,
                       entry_time_s=r.entry_time_s, record=record))
    truth = {
        "vehicle_model": 1,
        "truck": dict(truck),
        "suspension_factors_on_nominal": dict(TRUE_FACTORS),
        "static_axle_loads_kN": [front_kN, rear_kN],
        "road": {"iso8608_class": ROAD_CLASS, "camber_rise_m": CAMBER_RISE_M,
                 "survey_step_m": SURVEY_STEP_M},
        "bridge_modes": N_MODES,
        "noise_ratio": spec.noise_ratio,
        "runs": [r.__dict__ for r in runs],
    }
    return tuple(out), {"T1": vehicle}, surveyed_profile(x, elevation), truth
