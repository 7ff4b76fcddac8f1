"""Vehicle identification of one passage: the entry point and the bootstrap method.

``identify_passage`` takes arrays (no files): a bridge, the nominal vehicle, the record, the
run's kinematics and a road. The default method (``smc``) is
:mod:`fe_update.identify.record_identification`. The thesis's method (``bootstrap``) is kept
here: it runs the bootstrap filter of :mod:`.smc` over the model of :mod:`.model` (annealed
passes: the global search), refines its answer over the whole record and importance-samples
the posterior (:mod:`.refine`: the filter alone collapses onto seed-dependent points with a
spread far below its error), and re-simulates the passage with the posterior-mean
parameters to reconstruct the axle (interaction) forces and the predicted accelerations.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from fe_update.conventions import RECORD_SIGN
from fe_update.errors import InputError
from fe_update.identify.collectors import weighted_mean_std, weighted_quantiles
from fe_update.identify.model import VehicleParameterModel
from fe_update.identify.options import IdentifyOptions
from fe_update.identify.passage import Passage, PassageRecord, check_sensors, nominal_rate_hz
from fe_update.identify.priors import PriorSet
from fe_update.identify.refine import RecordResiduals, refine_posterior
from fe_update.identify.result import IdentificationResult
from fe_update.identify.smc import BootstrapFilter, FilterOptions
from fe_update.identify.vehicle_params import alias, build_vehicles, default_priors
from fe_update.vbi.profile import RoadProfile, smooth_road
from fe_update.vbi.solver import VBIStepper

#: FE modes of the bootstrap filter when it is given a model file (today's fixed count)
BOOTSTRAP_MODES = 20


def auto_substeps(frequencies_hz: np.ndarray, fs_hz: float, max_substeps: int = 16) -> int:
    """Newmark steps per record sample so that the highest retained bridge mode gets at least
    20 steps per period (average-acceleration period error (omega dt)^2 / 12 < 1 %), at most
    ``max_substeps``."""
    need = int(np.ceil(20.0 * float(np.max(frequencies_hz)) / fs_hz))
    return int(min(max(need, 1), max_substeps))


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
                     seed: int | None = None, progress=None) -> IdentificationResult:
    """Identify the vehicle parameters from one passage.

    bridge : a ModalBridge, or (``smc``) the BridgeModel whose modes up to the measurement
    chain's limit are kept; nominal : every key of the vehicle model (its masses carry the
    weighing; the bootstrap's identified keys give its prior centres, the others are held);
    record : the measured accelerations and sensors; passage : speed, lane, direction, entry
    time and road; options : see :class:`IdentifyOptions`; seed : recorded in the result;
    progress : optional :class:`fe_update.progress.Progress`.
    """
    if options.method == "smc":
        from fe_update.identify.record_identification import identify_whole_record

        return identify_whole_record(bridge, nominal, record, passage, options, rng, seed,
                                     progress)
    if not hasattr(bridge, "omega"):
        from fe_update.vbi.bridge import fe_bridge

        bridge = fe_bridge(bridge, BOOTSTRAP_MODES)
    return _bootstrap_passage(bridge, nominal, record, passage, options, rng, seed)


def _bootstrap_passage(bridge, nominal, record, passage, options, rng, seed):
    """The thesis's method: annealed bootstrap-filter passes, refinement, re-simulation."""
    setup, stepper, grid = _setup(bridge, nominal, record, passage, options)
    vm, fixed, priors, sigma, sub = (setup.vehicle_model, setup.fixed, setup.priors,
                                     setup.sigma, setup.substeps)
    filt = FilterOptions(n_particles=options.particles, ess_threshold=options.ess_threshold,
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
    check_sensors(sensors_xy, bridge.length_m, record.sensor_ids)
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
        static_wheel_load_N=sim.static_load_N[0], n_particles=options.particles, seed=seed)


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
    ref = refine_posterior(resid, priors, priors.to_internal(res.mean), options.particles,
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
