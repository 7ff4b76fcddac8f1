"""Parametric studies of the identification on simulated data (true bridge + true truck).

Each study varies one factor of a base case and identifies the Model-1 truck from a simulated
record with the same true parameters, giving a table of errors versus the truth:

- ``noise``      : measurement noise level (1, 5, 10 % of the RMS signal);
- ``sensor``     : accelerometer location (midspan, quarter span, three-quarter span);
- ``prior``      : width of the prior range (see ``default_priors``);
- ``particles``  : number of particles.

The base case (:class:`StudyCase`) is the 25 m simply supported beam of the identification
tests with ISO 8608 class B roughness. Every setting is identified by both methods, the
default tempered SMC (``smc``) beside the thesis's bootstrap particle filter (``bootstrap``),
on the same record: tables have one row per setting and method (the plots are drawn by
:mod:`fe_update.report.identify_studies`, one panel per method).

The weighing: ``bootstrap`` centres its prior on the nominal truck, whose sprung masses are
8 % and 7 % off the true ones (the thesis's studies); ``smc`` takes the weighed axle loads as
its constraint, so it is given the loads of the true truck (what a weighbridge measures), with
the same nominal suspensions and dampers.
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
import pandas as pd
from pydantic import Field

from fe_update.identify.identification import (
    IdentifyOptions,
    Passage,
    PassageRecord,
    identify_passage,
)
from fe_update.identify.synthetic import simulate_run_record
from fe_update.identify.vehicle_params import nominal_vehicle
from fe_update.scenario import BridgeSpec, build_bridge
from fe_update.validation import StrictModel
from fe_update.vbi import build_road, iso8608_profiles

#: true / nominal factors of the simulated truck
TRUE_FACTORS = {"front_sprung_mass_kg": 1.08, "rear_sprung_mass_kg": 0.93,
                "front_suspension_N_m": 1.20, "rear_suspension_N_m": 0.85,
                "front_suspension_damping_Ns_m": 0.90, "rear_suspension_damping_Ns_m": 1.15}
MASSES = ("front_sprung_mass_kg", "rear_sprung_mass_kg")
#: the methods every study compares, the default first
METHODS = ("smc", "bootstrap")


#: the 25 m simply supported beam of the identification tests
BASE_BRIDGE = BridgeSpec(span_m=25.0, EI_Nm2=3.3292e10, mass_kg_m=9212.0, modes=4,
                         damping_ratio=0.02)


class StudyCase(StrictModel):
    """Base case of the studies (SI units; the bridge is a scenario ``[bridge]`` spec, by
    default an SS Euler-Bernoulli beam, built by :func:`fe_update.scenario.build_bridge`)."""

    bridge: BridgeSpec = BASE_BRIDGE
    speed_kmh: float = Field(default=60.0, gt=0)
    fs_hz: float = Field(default=200.0, gt=0)
    roughness_class: str = "B"
    noise_ratio: float = Field(default=0.05, gt=0, lt=1)
    sensor_fraction: float = Field(default=0.5, gt=0, lt=1)
    prior_width: float = Field(default=0.5, gt=0, lt=1.9)
    #: particles of each method (None: the method's default, 400 smc and 1000 bootstrap)
    n_particles: int | None = Field(default=None, ge=10)
    method: Literal["smc", "bootstrap"] = "smc"
    front_axle_load_kN: float = 60.0
    rear_axle_load_kN: float = 120.0
    axle_spacing_m: float = 4.0
    track_width_m: float = 1.8
    seed: int = 0


def run_case(case: StudyCase) -> dict:
    """Simulate the record of the case, identify, and return errors (%) vs the truth.

    Returns a dict: ``<parameter>_err_pct``, ``<parameter>_cov_pct`` (posterior std / mean),
    ``mean_abs_err_pct``, ``max_abs_err_pct``, ``runtime_s``.
    """
    bridge = build_bridge(case.bridge)
    span_m = sum(case.bridge.spans)
    nominal = nominal_vehicle(1, case.axle_spacing_m, case.track_width_m,
                              case.front_axle_load_kN, case.rear_axle_load_kN)
    truth = {k: nominal[k] * f for k, f in TRUE_FACTORS.items()}
    true_vehicle = dict(nominal, **truth)
    x = np.arange(-50.0, span_m + 60.0, 0.05)
    g = np.random.default_rng(case.seed)
    road = build_road(x, None, iso8608_profiles(x, case.roughness_class, g, 1,
                                                band=(0.05, 2.0)), None, 1)
    if case.method == "smc":  # weighed: the loads of the true truck (module docstring)
        nominal = dict(nominal, **{k: truth[k] for k in MASSES})
    sensors = np.array([[case.sensor_fraction * span_m, 0.0]])
    t, acc = simulate_run_record(bridge, dict(type="model1", **true_vehicle), case.speed_kmh,
                                 0.0, 1, sensors, case.fs_hz, case.noise_ratio,
                                 np.random.default_rng(case.seed + 1), 0.5, road=road)
    opts = IdentifyOptions(method=case.method, n_particles=case.n_particles,
                           noise_ratio=case.noise_ratio, prior_width=case.prior_width)
    t0 = time.perf_counter()
    res = identify_passage(bridge, nominal, PassageRecord(t, acc, sensors),
                           Passage(case.speed_kmh, 0.0, 1, 0.5, road), opts,
                           np.random.default_rng(case.seed + 2))
    row = {"runtime_s": time.perf_counter() - t0, "particles": opts.particles}
    errs = []
    for i, n in enumerate(res.names):
        if n not in truth:  # the default method's nuisance parameters
            continue
        e = 100.0 * (res.mean[i] / truth[n] - 1.0)
        errs.append(abs(e))
        row[f"{n}_err_pct"] = e
        row[f"{n}_cov_pct"] = 100.0 * res.std[i] / res.mean[i]
    row["mean_abs_err_pct"] = float(np.mean(errs))
    row["max_abs_err_pct"] = float(np.max(errs))
    return row


#: study name -> (StudyCase field, default settings, label)
STUDIES = {
    "noise": ("noise_ratio", (0.01, 0.05, 0.10), "noise level (fraction of RMS)"),
    "sensor": ("sensor_fraction", (0.5, 0.25, 0.75), "sensor position (fraction of span)"),
    "prior": ("prior_width", (0.2, 0.5, 1.0), "prior width"),
    "particles": ("n_particles", (250, 500, 1000, 2000), "number of particles"),
}


def run_study(name: str, base: StudyCase | None = None, settings=None,
              methods=METHODS) -> pd.DataFrame:
    """One study: a table with one row per setting of the varied factor and method (the
    same record for both methods: the record's seeds are the case's)."""
    if name not in STUDIES:
        raise ValueError(f"study {name!r}: expected one of {sorted(STUDIES)}")
    field, default, _ = STUDIES[name]
    base = base or StudyCase()
    rows = []
    for value in settings or default:
        for method in methods:
            case = base.model_copy(update={field: value, "method": method})
            rows.append({field: value, "method": method, **run_case(case)})
    return pd.DataFrame(rows)
