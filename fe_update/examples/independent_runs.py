"""Truck-run records made by a chain independent of the identifier (issue 11, item 5).

What makes a record here, and what the identifier never sees:

* the bridge: the full sparse FE model of the TRUE bridge on a mesh ``mesh_factor`` (2) times
  finer than the model file's in both deck directions, every mode that mesh has, Rayleigh
  damping with the model's ratio at the first mode and at ``rayleigh_upper_hz`` (the modes
  between are less damped) or, with ``damping_law = "flat"``, a flat ``flat_ratio`` for
  every mode up to ``flat_upper_hz`` (a rank-k modal term on the Rayleigh matrix, which the
  modes above keep: :class:`fe_update.examples.fe_moving_loads.ModalDamping`; a deck whose
  damping is not of the Rayleigh form a measured law fits), integrated directly with
  Newmark average acceleration and one LU factorisation
  (:mod:`fe_update.examples.fe_moving_loads`), at 20 x fs: at 10 x fs the
  accelerations below 0.4 fs of a moving load differed by ~5 % RMS from a converged solution
  (period errors of the modes near the cut-off accumulating over the passage), at 20 x fs by
  ~1.5 %;
* the truck: the equations of motion of :mod:`fe_update.examples.truck_ode`, integrated with
  DOP853, on tyres with a 0.2 m contact patch (the identifier assumes point contact), its
  tyre stiffnesses and unsprung masses off :data:`fe_update.identify.vehicle_params.
  TRUCK_DEFAULTS`, starting ``run_up_m`` before the bridge on the true road;
* the coupling: waveform relaxation over the whole passage (truck on the previous iterate's
  deck displacement under its wheels -> tyre forces -> bridge -> deck displacement; until the
  largest change of a tyre force is below ``relax_tol`` of its largest dynamic part). Each
  sweep multiplies the error by about k_tyre x (deck compliance at the wheel) ~ 1e-2;
* the road: two wheel tracks (ISO 8608 class A common part, half-amplitude differential part,
  wavelengths down to 0.2 m, on a 0.01 m grid) plus a parabolic pre-camber; the workbook's
  survey samples both tracks every ``survey_step_m`` with an independent error of
  ``survey_error_mm`` (std) and rounds to 0.1 mm, so the survey differs from the true road by
  that error and by every wavelength shorter than twice its step;
* the weighing: each static axle load with a relative error of ``weighing_error`` (std);
* the logger: simulation at ``rate_factor`` (20) x fs, the delay-compensated FIR decimation
  filter of :mod:`fe_update.examples.logger` (flat to 0.4 fs, -6 dB at 0.45 fs), sampling at
  fs, then 5 % Gaussian noise of each channel's RMS while the truck is on the bridge.

Nothing here calls the VBI solver (:mod:`fe_update.vbi.solver`) or the identifier's vehicle
models. The ISO 8608 road generator and the camber shape of :mod:`fe_update.vbi.profile` are
used (they make the road, they do not compute a response).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

from fe_update.conventions import GRAVITY_M_S2
from fe_update.examples.fe_moving_loads import (
    ModalDamping,
    MovingLoadNewmark,
    patch_weights,
    wheel_stencil,
)
from fe_update.examples.logger import add_noise, log_signal
from fe_update.examples.truck_ode import Truck, integrate_truck, truck_from_keys
from fe_update.fe import modal_analysis
from fe_update.fe.bridge import build_bridge
from fe_update.model.access import refined_mesh
from fe_update.vbi.direct_fe import rayleigh_coefficients, rayleigh_damping_ratios
from fe_update.vbi.profile import camber, iso8608_profiles
from fe_update.workbook import Profile, Record, Run, Vehicle

#: the true Model-1 test truck (~18.6 t): suspension 1.15 / 0.85 x, dampers 1.2 / 0.85 x,
#: tyres 1.14 / 0.89 x and unsprung masses 1.17 / 0.85 x the identifier's typical values
TRUE_MODEL1 = {
    "type": "model1",
    "front_sprung_mass_kg": 5600.0, "front_unsprung_mass_kg": 700.0,
    "rear_sprung_mass_kg": 11400.0, "rear_unsprung_mass_kg": 850.0,
    "front_suspension_N_m": 4.6e5, "rear_suspension_N_m": 8.5e5,
    "front_suspension_damping_Ns_m": 1.2e4, "rear_suspension_damping_Ns_m": 1.7e4,
    "front_tyre_N_m": 2.0e6, "rear_tyre_N_m": 3.1e6,
    "axle_spacing_m": 4.5, "track_width_m": 2.0,
}


def _model3_truck() -> dict:
    """The true Model-3 truck: the Model-1 truck's masses on four corners, body inertias
    +10 % (pitch) and -8 % (roll) off the identifier's rigid-body estimates, corner
    suspensions 1.15 / 0.90 / 0.88 / 1.10 x the typical half-axle values."""
    ms, spacing, track = 17000.0, 4.5, 2.0
    a1 = spacing * 11400.0 / 17000.0
    out = {"type": "model3", "sprung_mass_kg": ms,
           "pitch_inertia_kg_m2": 1.10 * ms * a1 * (spacing - a1),
           "roll_inertia_kg_m2": 0.92 * ms * (0.5 * track) ** 2,
           "front_axle_to_cg_m": a1, "axle_spacing_m": spacing, "track_width_m": track}
    k = {"front_left": 1.15, "front_right": 0.90, "rear_left": 0.88, "rear_right": 1.10}
    c = {"front_left": 1.10, "front_right": 0.90, "rear_left": 1.05, "rear_right": 0.95}
    for corner, k_factor in k.items():
        front = corner.startswith("front")
        out[f"{corner}_unsprung_mass_kg"] = 350.0 if front else 425.0
        out[f"{corner}_suspension_N_m"] = k_factor * (2.0e5 if front else 5.0e5)
        out[f"{corner}_suspension_damping_Ns_m"] = c[corner] * (5.0e3 if front else 1.0e4)
        out[f"{corner}_tyre_N_m"] = 1.0e6 if front else 1.55e6
    return out


TRUE_MODEL3 = _model3_truck()


@dataclass(frozen=True)
class GeneratorSpec:
    """Every choice of the independent chain (SI units; see the module docstring)."""

    rate_factor: int = 20
    mesh_factor: int = 2
    rayleigh_upper_hz: float = 30.0
    damping_law: Literal["rayleigh", "flat"] = "rayleigh"
    flat_ratio: float = 0.025
    flat_upper_hz: float = 80.0
    patch_length_m: float = 0.2
    patch_points: int = 5
    run_up_m: float = 60.0
    free_vibration_s: float = 1.0
    noise_ratio: float = 0.05
    road_class: str = "A"
    road_band_cycles_m: tuple[float, float] = (0.01, 5.0)
    track_difference: float = 0.5
    camber_rise_m: float = 0.015
    road_dx_m: float = 0.01
    road_margin_m: float = 40.0
    survey_step_m: float = 0.1
    survey_error_mm: float = 0.3
    survey_resolution_mm: float = 0.1
    weighing_error: float = 0.005
    relax_tol: float = 1e-5
    relax_max_iter: int = 20

    def __post_init__(self):
        if self.damping_law not in ("rayleigh", "flat"):
            raise ValueError(f"damping_law {self.damping_law!r}: expected 'rayleigh' or 'flat'")


@dataclass(frozen=True)
class RunSpec:
    """One passage: run_id, speed_kmh, lane_y_m, direction (+1/-1), entry_time_s (record
    time of the front axle at the bridge entrance; on the simulation grid)."""

    run_id: str
    speed_kmh: float
    lane_y_m: float
    direction: int
    entry_time_s: float = 2.0


#: the shipped example's runs: two speeds and two lanes (the +y lane driven towards -x)
EXAMPLE_RUNS = (
    RunSpec("R1", 40.0, -1.75, +1),
    RunSpec("R2", 40.0, +1.75, -1),
    RunSpec("R3", 70.0, -1.75, +1),
    RunSpec("R4", 70.0, +1.75, -1),
)


@dataclass(frozen=True)
class TrueRoad:
    """x (n,) m uniform; left, right (n,) m elevations (up +) of the two wheel tracks."""

    x: np.ndarray
    left: np.ndarray
    right: np.ndarray

    def track(self, index: int, x: np.ndarray) -> np.ndarray:
        return np.interp(x, self.x, self.left if index == 0 else self.right)


def true_road(length_m: float, spans_m, gen: GeneratorSpec, rng) -> TrueRoad:
    """The true two-track road over the run-up, the bridge and a run-out."""
    lo = -gen.run_up_m - gen.road_margin_m
    x = np.arange(lo, length_m + gen.road_margin_m + gen.road_dx_m / 2, gen.road_dx_m)
    common, diff = iso8608_profiles(x, gen.road_class, rng, 2, band=gen.road_band_cycles_m)
    base = common + camber(x, spans_m, gen.camber_rise_m)
    half = 0.5 * gen.track_difference * diff
    return TrueRoad(x, base + half, base - half)


def survey_chainages(road: TrueRoad, gen: GeneratorSpec, margin_m: float = 30.0,
                     length_m: float | None = None) -> np.ndarray:
    """Chainages (n,) m of the survey: every survey_step_m from -margin to L + margin."""
    end = (length_m if length_m is not None else road.x[-1] - margin_m) + margin_m
    return np.round(np.arange(-margin_m, end + 1e-9, gen.survey_step_m), 6)


def survey(road: TrueRoad, gen: GeneratorSpec, rng, margin_m: float = 30.0,
           length_m: float | None = None) -> tuple[Profile, dict]:
    """The ``profile`` sheet: both tracks every survey_step_m from -margin to L + margin,
    each point with an independent N(0, survey_error_mm) error, rounded to the resolution;
    the centreline is the mean of the two surveyed tracks. Returns (Profile, error facts)."""
    ch = survey_chainages(road, gen, margin_m, length_m)
    res = gen.survey_resolution_mm

    def measured(track):
        true_mm = road.track(track, ch) * 1e3
        meas = np.round((true_mm + gen.survey_error_mm * rng.standard_normal(ch.size)) / res)
        return meas * res, true_mm

    left, true_l = measured(0)
    right, true_r = measured(1)
    centre = np.round(0.5 * (left + right) / res) * res
    err = np.concatenate([left - true_l, right - true_r])
    facts = {"survey_error_mm_std": gen.survey_error_mm, "measured_error_mm_rms":
             float(np.sqrt(np.mean(err**2))), "step_m": gen.survey_step_m, "resolution_mm": res}
    return Profile(chainage_m=ch, elevation_mm=centre, left_mm=left, right_mm=right), facts


def exact_profile(road: TrueRoad, gen: GeneratorSpec, margin_m: float = 30.0,
                  length_m: float | None = None) -> Profile:
    """The ``profile`` sheet of a survey without error: the true tracks (mm, unrounded) at
    the survey's chainages, the centreline their mean (the oracle of the acceptance study:
    what the identifier would do if it knew the road)."""
    ch = survey_chainages(road, gen, margin_m, length_m)
    left, right = (road.track(i, ch) * 1e3 for i in (0, 1))
    return Profile(chainage_m=ch, elevation_mm=0.5 * (left + right), left_mm=left,
                   right_mm=right)


def road_and_survey(true_model, gen: GeneratorSpec, stream) -> tuple[TrueRoad, Profile, dict]:
    """The first draws of a case's stream (:func:`make_independent_runs`): the true road over
    the bridge of ``true_model`` and its survey, (TrueRoad, Profile, survey facts)."""
    length = float(sum(true_model.geometry.spans_m))
    road = true_road(length, true_model.geometry.spans_m, gen, stream)
    profile, facts = survey(road, gen, stream, length_m=length)
    return road, profile, facts


def case_stream(seed: int) -> np.random.Generator:
    """The stream every draw of a case's chain comes from (:func:`make_independent_runs`)."""
    return np.random.default_rng([seed, 2])


def weighed_axle_loads_kN(truck: Truck, gen: GeneratorSpec, rng) -> tuple[float, float]:
    """Front and rear static axle loads (kN, to 10 N) as weighed with a relative error."""
    P = truck.static_load_N
    front = P[truck.wheel_offset_m == 0].sum()
    rear = P[truck.wheel_offset_m > 0].sum()
    err = 1.0 + gen.weighing_error * rng.standard_normal(2)
    return round(front * err[0] / 1e3, 2), round(rear * err[1] / 1e3, 2)


@dataclass(frozen=True)
class FineBridge:
    """The true bridge on the refined mesh with its Newmark integrator (one LU); flat_modes:
    how many of its modes have the flat law's ratio (0: Rayleigh damping)."""

    newmark: MovingLoadNewmark
    length_m: float
    first_hz: float
    rayleigh: tuple[float, float]
    n_dof: int
    flat_modes: int = 0


#: modes computed at a time while looking for every mode below flat_upper_hz
_MODE_BATCH = 40


def _modes_below(fe, upper_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies (k,) Hz and mass-normalised shapes (k, n_dof) of every mode of fe below
    upper_hz (the lowest 40, 80, ... modes computed until one lies above it)."""
    n = _MODE_BATCH
    while True:
        modes = modal_analysis(fe, n)
        if modes.frequencies_hz[-1] > upper_hz:
            keep = modes.frequencies_hz <= upper_hz
            return modes.frequencies_hz[keep], modes.shapes[keep]
        n += _MODE_BATCH


def fine_bridge(true_model, sensors_xy, dt_s: float, gen: GeneratorSpec) -> FineBridge:
    """Refine the true model's mesh, assemble it and factorise the Newmark matrix (with the
    flat law's modal term when ``gen.damping_law`` is "flat")."""
    fine = refined_mesh(true_model, gen.mesh_factor)
    fe = build_bridge(fine)
    f1 = float(modal_analysis(fe, 1).frequencies_hz[0])
    ab = rayleigh_coefficients(true_model.damping.ratio, f1, gen.rayleigh_upper_hz)
    modal, n_flat = None, 0
    if gen.damping_law == "flat":
        f, shapes = _modes_below(fe, gen.flat_upper_hz)
        modal = ModalDamping.for_ratios(fe, f, shapes, np.full(f.size, gen.flat_ratio), ab)
        n_flat = f.size
    return FineBridge(MovingLoadNewmark(fe, ab, dt_s, sensors_xy, modal),
                      float(sum(true_model.geometry.spans_m)), f1, ab, fe.n_dof, n_flat)


def true_damping_ratios(frequencies_hz, bridge_facts: dict) -> np.ndarray:
    """The chain bridge's damping ratio (n,) at frequencies (n,) Hz from a truth file's
    ``bridge`` facts: its Rayleigh law (``rayleigh_alpha_beta``; with a flat law that is only
    the base the modes above ``flat_upper_hz`` keep), or ``flat_ratio`` up to
    ``flat_upper_hz``. Truth files written before ``damping_law`` existed are Rayleigh. The
    generator cuts by its fine mesh's modes, this by frequency: the two agree except for a
    mode within a mesh's frequency error of the cut (the modes sheets stop below 20 Hz)."""
    f = np.asarray(frequencies_hz, float)
    ratios = rayleigh_damping_ratios(f, *bridge_facts["rayleigh_alpha_beta"])
    if bridge_facts.get("damping_law", "rayleigh") == "flat":
        ratios = np.where(f <= bridge_facts["flat_upper_hz"], bridge_facts["flat_ratio"], ratios)
    return ratios


@dataclass(frozen=True)
class Kinematics:
    """Step grid t = k dt, k = -n_pre..n_post (t = 0: front axle at the entrance); contact
    point positions x (n_t, n_w, n_p), y (n_w, n_p); global road track per point (n_w, n_p);
    k_bridge: the first step of the bridge window (loads still off the deck)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    track: np.ndarray
    k_bridge: int


def kinematics(truck: Truck, run: RunSpec, length_m: float, dt: float,
               gen: GeneratorSpec) -> Kinematics:
    v = run.speed_kmh / 3.6
    # the truck starts at a multiple of 10 ms before the entry, whatever the step, so that
    # runs at different steps share their initial condition (time-step convergence checks)
    n_pre = round(0.01 * np.ceil(gen.run_up_m / (v * 0.01)) / dt)
    t_end = (length_m + truck.wheel_offset_m.max()) / v + gen.free_vibration_s
    t = dt * np.arange(-n_pre, int(np.ceil(t_end / dt)) + 1)
    entry = 0.0 if run.direction == 1 else length_m
    front = entry + run.direction * v * t
    x_w = front[:, None] - run.direction * truck.wheel_offset_m[None]
    x = np.repeat(x_w[:, :, None], truck.point_y_m.shape[1], axis=2)
    y = run.lane_y_m + run.direction * truck.point_y_m
    track = truck.point_track if run.direction == 1 else 1 - truck.point_track
    reach = 0.5 * gen.patch_length_m / v
    k_bridge = max(int(np.searchsorted(t, -reach)) - 3, 0)
    return Kinematics(t, x, y, track, k_bridge)


def road_under_wheels(road: TrueRoad, kin: Kinematics, gen: GeneratorSpec) -> np.ndarray:
    """(n_t, n_w) road elevation (up +) under each wheel: mean over its contact points of
    the patch-weighted road."""
    offs, w = patch_weights(gen.patch_length_m, gen.patch_points)
    out = np.zeros(kin.x.shape[:2])
    n_p = kin.x.shape[2]
    for p in range(n_p):
        for j in range(kin.x.shape[1]):
            pts = kin.x[:, j, p][:, None] + offs[None]
            out[:, j] += (road.track(int(kin.track[j, p]), pts) @ w) / n_p
    return out


@dataclass(frozen=True)
class CoupledPassage:
    """The converged passage on the fast grid: t (n_t,) s from the entrance; acc, disp
    (n_t, n_s) sensor accelerations / displacements (z up); force (n_t, n_w) tyre forces
    (compression +); deck (n_t, n_w) deck displacement under each wheel (up +); sweeps and
    the relative force change of the last sweep."""

    t: np.ndarray
    acc: np.ndarray
    disp: np.ndarray
    force: np.ndarray
    deck: np.ndarray
    sweeps: int
    last_change: float


def couple(bridge: FineBridge, truck: Truck, road_wheels: np.ndarray, kin: Kinematics,
           gen: GeneratorSpec) -> CoupledPassage:
    """Waveform relaxation of truck and bridge over the whole passage (module docstring),
    accelerated by Anderson mixing of the deck waveform (Walker & Ni 2011; for this affine
    fixed-point map it is equivalent to GMRES). Converged when the tyre-force change the
    last deck residual implies, ``k_t |G(d) - d|``, is below relax_tol of the largest dynamic
    tyre force."""
    kb = kin.k_bridge
    stencil = wheel_stencil(bridge.newmark.fe, kin.x[kb:], kin.y, gen.patch_length_m,
                            gen.patch_points)
    deck = np.zeros_like(road_wheels)
    mixer = _Anderson(memory=5)
    for sweep in range(1, gen.relax_max_iter + 1):
        _, force = integrate_truck(truck, kin.t, road_wheels + deck)
        acc, disp, deck_b = bridge.newmark.run(stencil, force[kb:])
        mapped = np.zeros_like(road_wheels)
        mapped[kb:] = deck_b
        change = float(np.max(np.abs(truck.k_t * (mapped - deck)))
                       / np.max(np.abs(force - truck.static_load_N)))
        if change < gen.relax_tol:
            break
        deck = mixer.next(deck, mapped)
    else:
        raise RuntimeError(f"waveform relaxation did not converge in {gen.relax_max_iter} "
                           f"sweeps (last change {change:.2e})")
    full = np.zeros((kin.t.size, acc.shape[1]))
    full_d = np.zeros_like(full)
    full[kb:], full_d[kb:] = acc, disp
    return CoupledPassage(kin.t, full, full_d, force, mapped, sweep, change)


class _Anderson:
    """Anderson mixing for a fixed point d = G(d): from the last ``memory`` pairs
    (d_i, G(d_i)), ``d_next = G(d) - dG gamma`` with gamma the least-squares fit of the
    residual differences (Walker & Ni 2011, eq. 2.1 with beta = 1)."""

    def __init__(self, memory: int):
        self.memory, self.d, self.g = memory, [], []

    def next(self, d: np.ndarray, g: np.ndarray) -> np.ndarray:
        self.d.append(d.ravel())
        self.g.append(g.ravel())
        self.d, self.g = self.d[-self.memory - 1:], self.g[-self.memory - 1:]
        if len(self.d) == 1:
            return g
        r = np.array(self.g) - np.array(self.d)
        dr = np.diff(r, axis=0).T
        dg = np.diff(np.array(self.g), axis=0).T
        gamma = np.linalg.lstsq(dr, r[-1], rcond=None)[0]
        return (g.ravel() - dg @ gamma).reshape(g.shape)


def record_of(passage: CoupledPassage, run: RunSpec, fs_hz: float, on_bridge_s: float,
              gen: GeneratorSpec, rng) -> tuple[np.ndarray, np.ndarray]:
    """The logger's record (time_s (n,), acc (n, n_s) m/s2, z up) of a coupled passage: the
    bridge at rest before the entry, the fast signal, the FIR decimation, the noise."""
    dt = 1.0 / (fs_hz * gen.rate_factor)
    k_entry = round(run.entry_time_s / dt)
    if abs(k_entry * dt - run.entry_time_s) > 1e-9:
        raise ValueError(f"entry_time_s = {run.entry_time_s} is not on the {1 / dt:g} Hz grid")
    k0 = int(np.searchsorted(passage.t, -1e-12))  # index of t = 0
    fast = np.zeros((k_entry + passage.t.size - k0, passage.acc.shape[1]))
    fast[k_entry:] = passage.acc[k0:]
    fast[max(k_entry - k0, 0):k_entry] = passage.acc[max(k0 - k_entry, 0):k0]
    rec = log_signal(fast, gen.rate_factor)
    time_s = np.arange(rec.shape[0]) / fs_hz
    on = (time_s >= run.entry_time_s) & (time_s <= run.entry_time_s + on_bridge_s)
    return np.round(time_s, 6), add_noise(rec, gen.noise_ratio, on, rng)


def run_truth(run: RunSpec, passage: CoupledPassage, truck: Truck) -> dict:
    return {**asdict(run), "relaxation_sweeps": passage.sweeps,
            "relaxation_last_change": passage.last_change,
            "min_tyre_force_N": float(passage.force.min()),
            "loss_of_contact": bool(np.any(passage.force <= 0.0)),
            "wheels": list(truck.wheel_names)}


def simulate_runs(true_model, sensors_xy, fs_hz: float, runs, truck_params: dict,
                  road: TrueRoad, gen: GeneratorSpec, rng):
    """Records (time_s, acc) of every run and their truth entries."""
    dt = 1.0 / (fs_hz * gen.rate_factor)
    bridge = fine_bridge(true_model, sensors_xy, dt, gen)
    truck = truck_from_keys(truck_params)
    records, truths = [], []
    for run in runs:
        kin = kinematics(truck, run, bridge.length_m, dt, gen)
        passage = couple(bridge, truck, road_under_wheels(road, kin, gen), kin, gen)
        on_s = (bridge.length_m + truck.wheel_offset_m.max()) / (run.speed_kmh / 3.6)
        records.append(record_of(passage, run, fs_hz, on_s, gen, rng))
        truths.append(run_truth(run, passage, truck))
    facts = {"fine_mesh_factor": gen.mesh_factor, "fine_mesh_dof": bridge.n_dof,
             "first_frequency_hz": bridge.first_hz, "rayleigh_alpha_beta": list(bridge.rayleigh),
             "rayleigh_anchor_hz": [bridge.first_hz, gen.rayleigh_upper_hz],
             "damping_ratio_at_anchors": true_model.damping.ratio,
             "simulation_rate_hz": fs_hz * gen.rate_factor, "damping_law": gen.damping_law}
    if gen.damping_law == "flat":
        facts.update(flat_ratio=gen.flat_ratio, flat_upper_hz=gen.flat_upper_hz,
                     flat_modes=bridge.flat_modes)
    return records, truths, facts, truck


def make_independent_runs(true_model, sensors, spec, rng=None, runs=None,
                          truck=TRUE_MODEL1, gen: GeneratorSpec = GeneratorSpec(),
                          seed: int | None = None):
    """Runs, vehicles, profile and truth for :func:`fe_update.examples.make_field_test`
    (its ``run_maker``). The chain draws from its own stream (:func:`case_stream`; seed:
    ``spec.seed`` unless given), so the records do not depend on what else the field test
    draws; ``rng`` is not used."""
    runs = EXAMPLE_RUNS if runs is None else runs
    stream = case_stream(spec.seed if seed is None else seed)
    road, profile, survey_facts = road_and_survey(true_model, gen, stream)
    xy = np.array([[s.x_m, s.y_m] for s in sensors])
    records, truths, facts, tr = simulate_runs(true_model, xy, spec.fs_hz, runs, truck, road,
                                               gen, stream)
    front_kN, rear_kN = weighed_axle_loads_kN(tr, gen, stream)
    vehicle = Vehicle(vehicle_id="T1", axle_count=2, axle_spacing_m=truck["axle_spacing_m"],
                      track_width_m=truck["track_width_m"], front_axle_load_kN=front_kN,
                      rear_axle_load_kN=rear_kN)
    ids = tuple(s.sensor_id for s in sensors)
    out = []
    for r, (time_s, acc) in zip(runs, records):
        rec = Record(sheet=f"run_{r.run_id}", time_s=time_s, data=acc, sensor_ids=ids,
                     sampling_rate_hz=spec.fs_hz)
        out.append(Run(run_id=r.run_id, vehicle_id="T1", speed_kmh=r.speed_kmh,
                       lane_y_m=r.lane_y_m, direction=r.direction, record_sheet=rec.sheet,
                       entry_time_s=r.entry_time_s, record=rec))
    P = tr.static_load_N
    truth = {"vehicle_model": 1 if truck["type"] == "model1" else 3, "truck": dict(truck),
             "generator": "fe_update.examples.independent_runs", "spec": asdict(gen),
             "static_axle_loads_kN_true": [float(P[tr.wheel_offset_m == 0].sum() / 1e3),
                                           float(P[tr.wheel_offset_m > 0].sum() / 1e3)],
             "static_axle_loads_kN_weighed": [front_kN, rear_kN], "bridge": facts,
             "survey": survey_facts, "gravity_m_s2": GRAVITY_M_S2, "runs": truths,
             "record_sign": "accelerations positive up (z)", "noise_ratio": gen.noise_ratio}
    return tuple(out), {"T1": vehicle}, profile, truth
