"""Vehicle identification of one passage: options, the filter run and the re-simulation.

``identify_passage`` takes arrays (no files): a modal bridge, the nominal vehicle, the record,
the run's kinematics and a road; it runs the bootstrap filter of :mod:`.smc` over the model of
:mod:`.model` (annealed passes: the global search), refines its answer over the whole record
and importance-samples the posterior (:mod:`.refine`: the filter alone collapses onto
seed-dependent points with a spread far below its error), and re-simulates the passage with
the posterior-mean parameters to reconstruct the axle (interaction) forces and the predicted
accelerations.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from fe_update.conventions import RECORD_SIGN
from fe_update.errors import InputError
from fe_update.identify.collectors import weighted_mean_std, weighted_quantiles
from fe_update.identify.model import VehicleParameterModel
from fe_update.identify.priors import PriorSet
from fe_update.identify.refine import RecordResiduals, refine_posterior
from fe_update.identify.result import IdentificationResult
from fe_update.identify.smc import BootstrapFilter, FilterOptions
from fe_update.identify.vehicle_params import alias, build_vehicles, default_priors
from fe_update.vbi.profile import RoadProfile, smooth_road
from fe_update.vbi.solver import VBIStepper


class IdentifyOptions(BaseModel):
    """Options of one identification (all ranges declared here).

    noise_ratio : measurement noise std as a fraction of each sensor's RMS over the filtered
    window (used unless noise_std_m_s2 is given); prior_width : see
    :func:`~fe_update.identify.vehicle_params.default_priors`; discount : Liu-West delta;
    free_vibration_s : also filter this long after the last axle leaves; substeps : Newmark
    steps per record sample (the coupled system is integrated at dt = 1 / (fs substeps) so
    that the bridge modes are resolved; the record is sampled every ``substeps`` levels);
    default :func:`auto_substeps`; move_when : Liu-West move at every step or only after resampling;
    outlier_sigma : gross-error guard of the likelihood (see ``VehicleParameterModel``);
    kernel_floor : floor of the Liu-West kernel std; anneal : noise-inflation factor of each
    pass over the record (default (10, 3, 1.5, 1): early passes with inflated noise find the
    region of the posterior without locking onto a wrong point, the final pass uses the noise
    and draws its initial particles from a Gaussian fitted to the previous pass, widened by
    ``proposal_inflation`` and importance-corrected to the prior, so it targets the posterior of
    the prior); the history is that of the final pass. refine : follow the filter by the
    whole-record least-squares refinement and importance-sampled posterior of
    :mod:`fe_update.identify.refine` (the reported mean, std and ci95 are then those of the
    refined posterior; the filter alone degenerates onto seed-dependent points, see there);
    refine_substeps : Newmark steps per sample of that stage (at least ``substeps``; finer
    steps remove the step-size part of the model error, which the filter's global search
    tolerates but the final fit would turn into bias); refine_proposal_scale : widening of
    the Laplace proposal of the final importance sampling; priors : the identified
    parameters and their priors (default :func:`~fe_update.identify.vehicle_params.
    default_priors` of ``prior_width`` around the nominal vehicle).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    vehicle_model: Literal[1, 2, 3] = 1
    n_particles: int = Field(default=1000, ge=10, le=200_000)
    ess_threshold: float = Field(default=0.5, gt=0.0, le=1.0)
    discount: float = Field(default=0.95, gt=1.0 / 3.0, le=1.0)
    noise_ratio: float = Field(default=0.05, gt=0.0, lt=1.0)
    noise_std_m_s2: float | None = Field(default=None, gt=0.0)
    prior_width: float = Field(default=0.5, gt=0.0, lt=1.9)
    free_vibration_s: float = Field(default=0.0, ge=0.0, le=30.0)
    substeps: int | None = Field(default=None, ge=1, le=50)
    move_when: Literal["always", "resampled"] = "resampled"
    outlier_sigma: float = Field(default=30.0, gt=3.0)
    kernel_floor: float = Field(default=0.003, ge=0.0, le=0.2)
    anneal: tuple[float, ...] = Field(default=(10.0, 3.0, 1.5, 1.0), min_length=1, max_length=6)
    proposal_inflation: float = Field(default=2.0, ge=1.0, le=10.0)
    refine: bool = True
    refine_substeps: int = Field(default=16, ge=1, le=50)
    refine_proposal_scale: float = Field(default=1.5, ge=1.0, le=5.0)
    priors: PriorSet | None = None

    @field_validator("anneal")
    @classmethod
    def _anneal(cls, v):
        if any(not 1.0 <= f <= 100.0 for f in v) or v[-1] != 1.0:
            raise ValueError(f"anneal = {list(v)}: expected noise factors in [1, 100] ending "
                             f"with 1.0 (the last pass uses the stated noise)")
        return v


def auto_substeps(frequencies_hz: np.ndarray, fs_hz: float, max_substeps: int = 16) -> int:
    """Newmark steps per record sample so that the highest retained bridge mode gets at least
    20 steps per period (average-acceleration period error (omega dt)^2 / 12 < 1 %), at most
    ``max_substeps``."""
    need = int(np.ceil(20.0 * float(np.max(frequencies_hz)) / fs_hz))
    return int(min(max(need, 1), max_substeps))


def nominal_rate_hz(time_s: np.ndarray) -> float:
    """Sampling rate (Hz) of a record from its time stamps (n_samples,) s: the mean rate over
    the record, rounded to 1e-6 Hz.

    The rounding matters: workbook time stamps are rounded (to 1 us), and a rate that is off
    by round-off shifts the VBI time grid by ~1e-13 m so that a wheel that should arrive
    exactly on a bearing line (e.g. the rear axle 4.5 m behind at 40 km/h: 0.405 s, a level of
    the 1 and 1.6 kHz grids) lands just off the deck; on elastic bearings that moves a step
    of the wheel load by one level, which changed chi2 / n by 70 % on the example workbook."""
    return float(np.round((time_s.size - 1) / (time_s[-1] - time_s[0]), 6))


def observed_on_grid(time_s: np.ndarray, acc: np.ndarray, entry_time_s: float,
                     grid_s: np.ndarray) -> np.ndarray:
    """Record samples at the filter's time levels ``entry_time_s + grid_s`` (linear
    interpolation when they are not on the record grid), truncated at the record end.

    time_s (n_samples,), acc (n_samples, n_sensors); returns (n_steps, n_sensors).
    """
    t = entry_time_s + grid_s
    if t[0] < time_s[0] - 1e-9:
        raise InputError(f"run entry_time_s = {entry_time_s:g} s is before the record starts "
                         f"({time_s[0]:g} s); expected a time inside the record")
    t = t[t <= time_s[-1] + 1e-9]
    if t.size < 10:
        raise InputError(f"run entry_time_s = {entry_time_s:g} s leaves {t.size} samples of "
                         f"the passage in the record (ends at {time_s[-1]:g} s); expected the "
                         f"record to cover the passage")
    return np.column_stack([np.interp(t, time_s, acc[:, j]) for j in range(acc.shape[1])])


@dataclass(frozen=True)
class PassageRecord:
    """The measured side of one passage.

    time_s (n_samples,) s; acc (n_samples, n_sensors) m/s2, positive up (workbook records);
    sensors_xy (n_sensors, 2) m deck coordinates; sensor_ids (n_sensors,) labels (default
    S1, S2, ...); run_id : the run's label in the result.
    """

    time_s: np.ndarray
    acc: np.ndarray
    sensors_xy: np.ndarray
    sensor_ids: tuple[str, ...] | None = None
    run_id: str = "run"


@dataclass(frozen=True)
class Passage:
    """How the truck crossed: speed_kmh; lane_y_m lateral position of its centreline (m);
    direction +1 (towards +x) or -1; entry_time_s record time at which the front axle
    enters the deck; road : the road under the wheels (default: a smooth road)."""

    speed_kmh: float
    lane_y_m: float
    direction: int
    entry_time_s: float
    road: RoadProfile | None = None


@dataclass(frozen=True)
class _Setup:
    """What every stage of one identification shares (built once by
    :func:`identify_passage`): the bridge, the template vehicle and its fixed keys, the
    passage with its road, the record's rate fs_hz and the filter's substeps, the sensors
    (n_sensors, 2) m, the priors, the observations (n_steps, n_sensors) and their noise std
    (n_sensors,) m/s2."""

    bridge: object
    vehicle_model: int
    template: object
    fixed: dict
    passage: Passage
    road: RoadProfile
    fs_hz: float
    substeps: int
    sensors_xy: np.ndarray
    priors: PriorSet
    observed: np.ndarray
    sigma: np.ndarray

    def stepper(self, substeps: int, free_vibration_s: float) -> VBIStepper:
        """VBIStepper of the passage on a grid of ``substeps`` Newmark steps per sample."""
        p = self.passage
        return VBIStepper(self.bridge, self.template, self.road, p.speed_kmh / 3.6, p.lane_y_m,
                          p.direction, 1.0 / (self.fs_hz * substeps), self.sensors_xy,
                          free_vibration_s=free_vibration_s)


def identify_passage(bridge, nominal: dict, record: PassageRecord, passage: Passage,
                     options: IdentifyOptions, rng: np.random.Generator,
                     seed: int | None = None) -> IdentificationResult:
    """Identify the vehicle parameters from one passage.

    bridge : ModalBridge; nominal : every key of the vehicle model (identified ones give the
    prior centres, the others are held fixed); record : the measured accelerations and
    sensors; passage : speed, lane, direction, entry time and road; options : see
    :class:`IdentifyOptions` (its ``priors`` default to ``options.prior_width`` around
    nominal); seed : recorded in the result.
    """
    setup, stepper, grid = _setup(bridge, nominal, record, passage, options)
    vm, fixed, priors, sigma, sub = (setup.vehicle_model, setup.fixed, setup.priors,
                                     setup.sigma, setup.substeps)
    filt = FilterOptions(n_particles=options.n_particles, ess_threshold=options.ess_threshold,
                         move_when=options.move_when)
    proposal = None
    for factor in options.anneal:
        model = VehicleParameterModel(stepper, vm, fixed, priors, setup.observed, sigma * factor,
                                      options.discount, RECORD_SIGN, sub, options.outlier_sigma,
                                      options.kernel_floor, proposal)
        res = BootstrapFilter(model, filt).run(rng)
        proposal = _proposal(priors.to_internal(res.final_values), res.final_weights,
                             options.proposal_inflation)
    mean, std, ci95 = res.mean, res.std, res.ci95
    if options.refine:
        mean, std, ci95 = _refined(setup, options, res, rng)
    return _result(setup, stepper, grid, record, options, res, (mean, std, ci95), seed)


def _setup(bridge, nominal, record: PassageRecord, passage: Passage, options: IdentifyOptions):
    """The shared :class:`_Setup`, the filter's stepper and its record grid (s)."""
    vm = options.vehicle_model
    priors = options.priors or default_priors(vm, nominal, options.prior_width)
    names = priors.names
    unknown = [n for n in names if n not in nominal]
    if unknown:
        raise InputError(f"prior parameter '{unknown[0]}' is not a key of vehicle Model-{vm}; "
                         f"expected one of {sorted(nominal)}")
    fixed = {k: v for k, v in nominal.items() if k not in names}
    sensors_xy = np.atleast_2d(np.asarray(record.sensors_xy, float))
    _check_sensors(sensors_xy, bridge.length_m, record.sensor_ids)
    time_s = np.asarray(record.time_s, float)
    fs = nominal_rate_hz(time_s)
    centre = np.array([[nominal[n] for n in names]])
    template = build_vehicles(vm, fixed, names, centre)
    road = passage.road or smooth_road(-50.0, bridge.length_m + 50.0)
    sub = options.substeps or auto_substeps(bridge.frequencies_hz, fs)
    setup = _Setup(bridge, vm, template, fixed, passage, road, fs, sub, sensors_xy, priors,
                   np.zeros((0, 0)), np.zeros(0))
    stepper = setup.stepper(sub, options.free_vibration_s)
    # the level at which the last axle leaves a deck on elastic bearings is a load
    # discontinuity whose Newmark response depends on the step size: stop one sample before it
    # unless free vibration is filtered too
    grid = stepper.time_s[::sub] if options.free_vibration_s > 0 else stepper.time_s[::sub][:-1]
    observed = observed_on_grid(time_s, np.asarray(record.acc, float), passage.entry_time_s,
                                grid)
    sigma = (np.full(observed.shape[1], options.noise_std_m_s2) if options.noise_std_m_s2
             else options.noise_ratio * np.sqrt(np.mean(observed**2, axis=0)))
    if not np.all(sigma > 0):
        raise InputError("run record: a sensor's acceleration is identically zero over the "
                         "passage; expected a measured signal (or give noise_std_m_s2)")
    return replace(setup, observed=observed, sigma=sigma), stepper, grid


def _result(setup: _Setup, stepper, grid, record: PassageRecord, options, res, posterior,
            seed) -> IdentificationResult:
    """The frozen result: the posterior, the filter's history and the passage re-simulated
    with the posterior mean."""
    mean, std, ci95 = posterior
    vm, names, observed, sub = (setup.vehicle_model, setup.priors.names, setup.observed,
                                setup.substeps)
    n = observed.shape[0]
    best = stepper.with_vehicle(build_vehicles(vm, setup.fixed, names, mean[None]))
    sim = best.simulate(record_vehicle=False)
    sids = tuple(record.sensor_ids) if record.sensor_ids is not None else tuple(
        f"S{j + 1}" for j in range(observed.shape[1]))
    return IdentificationResult(
        run_id=record.run_id, vehicle_model=vm, names=tuple(names),
        aliases=tuple(alias(vm, x) for x in names), mean=mean, std=std, ci95=ci95,
        prior_lower=setup.priors.lower, prior_upper=setup.priors.upper, fixed=setup.fixed,
        time_s=grid[:n], history_mean=res.history_mean, history_std=res.history_std,
        ess=res.ess, resampled=res.resampled, log_likelihood=res.log_likelihood,
        noise_std_m_s2=setup.sigma, sensor_ids=sids, measured_acc_m_s2=observed,
        predicted_acc_m_s2=RECORD_SIGN * sim.acc_m_s2[0, ::sub][:n],
        wheel_labels=tuple(sim.wheel_names), contact_force_N=sim.contact_N[0, ::sub][:n],
        static_wheel_load_N=sim.static_load_N[0], n_particles=options.n_particles, seed=seed)


def _refined(setup: _Setup, options: IdentifyOptions, res, rng):
    """Posterior (mean, std, ci95) of :func:`fe_update.identify.refine.refine_posterior`
    started from the filter's posterior mean, on a grid of ``max(sub, refine_substeps)``
    Newmark steps per sample (the record samples stay at the same times)."""
    fine = max(setup.substeps, options.refine_substeps)
    stepper = setup.stepper(fine, options.free_vibration_s)
    observed, priors = setup.observed, setup.priors
    n = min(observed.shape[0], stepper.time_s[::fine].size - 1)
    resid = RecordResiduals(stepper, setup.vehicle_model, setup.fixed, tuple(priors.names),
                            observed[:n], setup.sigma, fine, RECORD_SIGN)
    ref = refine_posterior(resid, priors, priors.to_internal(res.mean), options.n_particles,
                           rng, options.refine_proposal_scale)
    values = priors.to_natural(ref.z)
    mean, std = weighted_mean_std(values, ref.weights)
    ci95 = weighted_quantiles(values, ref.weights, np.array([0.025, 0.975]))
    return mean, std, ci95


def _proposal(z: np.ndarray, weights: np.ndarray, inflation: float):
    """Gaussian (mean (p,), cov (p, p)) in internal coordinates from a weighted cloud, its
    standard deviations widened by ``inflation`` and floored at 1 % (log coordinates)."""
    mean = weights @ z
    d = z - mean
    cov = inflation**2 * ((d * weights[:, None]).T @ d) + 1e-4 * np.eye(z.shape[1])
    return mean, cov


def _check_sensors(xy: np.ndarray, length_m: float, sensor_ids) -> None:
    for j, (x, _) in enumerate(xy):
        if not 0.0 < x < length_m:
            sid = sensor_ids[j] if sensor_ids is not None else j
            raise InputError(f"sensor {sid}: x_m = {x:g} is not on the bridge deck (0 < x < "
                             f"{length_m:g} m); check the sheet 'sensors'")
