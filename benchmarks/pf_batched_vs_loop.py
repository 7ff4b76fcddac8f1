"""Batched particle filter vs a per-particle Python loop (vehicle identification, Model-1).

Case: the example bridge (``models/example_bridge.toml``, 20 FE modes), a Model-1 truck at
60 km/h over a surveyed-like profile, two sensors, 200 Hz, 5 % noise, a full passage.

- batched: 2000 particles advance together through one ``VBIStepper`` (batch axis = particles);
- loop: the same filter where every particle has its own one-member stepper and the transition
  loops over particles in Python. It is run on a subset of LOOP_PARTICLES particles and its
  time is EXTRAPOLATED LINEARLY to 2000 particles (the loop's cost is proportional to N).

Prints both times and their ratio. Target: the batched filter under 10 s on 2 cores.
Run: ``python benchmarks/pf_batched_vs_loop.py``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fe_update.identify.identification import (
    IdentifyOptions,
    Passage,
    PassageRecord,
    identify_passage,
)
from fe_update.identify.model import VehicleParameterModel
from fe_update.identify.smc import BootstrapFilter, FilterOptions
from fe_update.identify.synthetic import RECORD_SIGN, simulate_run_record
from fe_update.identify.vehicle_params import build_vehicles, default_priors, nominal_vehicle
from fe_update.model import load_model
from fe_update.vbi.bridge import fe_bridge
from fe_update.vbi.profile import measured_road
from fe_update.vbi.solver import VBIStepper
from fe_update.workbook import Profile

N_PARTICLES = 2000
LOOP_PARTICLES = 50
FS = 200.0


class LoopedModel(VehicleParameterModel):
    """The same model with one stepper per particle and Python loops over particles."""

    def initial(self, n, rng):
        theta = self.priors.sample(n, rng)
        steppers = [self._stepper_for(theta[i:i + 1]) for i in range(n)]
        states = [s.initial_state() for s in steppers]
        return [self.priors.to_internal(theta), states, steppers,
                np.zeros((n, self.observed.shape[1]))]

    def move(self, p, weights, rng):
        from fe_update.identify.kernels import liu_west_move

        z = liu_west_move(p[0], weights, self.shrink, rng)
        theta = self.priors.to_natural(z)
        return [z, p[1], [self._stepper_for(theta[i:i + 1]) for i in range(z.shape[0])], p[3]]

    def propagate(self, p, k, rng):
        states, acc = list(p[1]), np.empty_like(p[3])
        for i, st in enumerate(p[2]):
            if k == 0:
                out = st.output(states[i], 0)
            else:
                for j in range((k - 1) * self.substeps, k * self.substeps):
                    states[i], out = st.step(states[i], j)
            acc[i] = self.record_sign * out.acc_m_s2[0]
        return [p[0], states, p[2], acc]

    def take(self, p, idx):
        return [p[0][idx], [p[1][i] for i in idx], [p[2][i] for i in idx], p[3][idx]]

    def summary(self, p):
        return self.priors.to_natural(p[0])

    def initial_log_weights(self, p):
        return np.zeros(p[0].shape[0])

    def log_likelihood(self, p, k):
        from fe_update.identify.kernels import gaussian_log_likelihood

        return gaussian_log_likelihood(p[3], self.observed[k], self.sigma)


def main() -> None:
    model = load_model(Path(__file__).resolve().parents[1] / "models" / "example_bridge.toml")
    t0 = time.perf_counter()
    bridge = fe_bridge(model, 20)
    t_modes = time.perf_counter() - t0
    nominal = nominal_vehicle(1, 4.0, 1.8, 60.0, 120.0)
    truth = dict(nominal, front_sprung_mass_kg=nominal["front_sprung_mass_kg"] * 1.05,
                 rear_suspension_N_m=nominal["rear_suspension_N_m"] * 0.9)
    chain = np.arange(-10.0, 35.0, 0.5)
    elev = 6.0 * np.sin(2 * np.pi * chain / 3.1) + 4.0 * np.sin(2 * np.pi * chain / 1.7)
    road = measured_road(Profile(chainage_m=chain, elevation_mm=elev),
                         np.arange(-60.0, 84.0 + 0.025, 0.05))
    sensors = np.array([[12.0, -1.2], [6.0, -1.2]])
    t, acc = simulate_run_record(bridge, dict(type="model1", **truth), 60.0, -1.5, 1, sensors,
                                 FS, 0.05, np.random.default_rng(1), 0.5, road=road)
    # one filter pass (what the loop below does), without the least-squares refinement; the
    # default identification makes len(anneal) = 4 such passes and then refines, timed
    # separately
    opts = IdentifyOptions(n_particles=N_PARTICLES, anneal=(1.0,), refine=False)

    t0, c0 = time.perf_counter(), time.process_time()
    record, passage = PassageRecord(t, acc, sensors), Passage(60.0, -1.5, 1, 0.5, road)
    res = identify_passage(bridge, nominal, record, passage, opts, np.random.default_rng(2))
    t_batched, c_batched = time.perf_counter() - t0, time.process_time() - c0

    t0, c0 = time.perf_counter(), time.process_time()
    full = identify_passage(bridge, nominal, record, passage,
                            IdentifyOptions(n_particles=N_PARTICLES), np.random.default_rng(2))
    t_full, c_full = time.perf_counter() - t0, time.process_time() - c0

    # the looped filter on the same observations and grid
    from fe_update.identify.identification import auto_substeps, observed_on_grid

    sub = auto_substeps(bridge.frequencies_hz, FS)
    priors = default_priors(1, nominal, opts.prior_width)
    fixed = {k: v for k, v in nominal.items() if k not in priors.names}
    template = build_vehicles(1, fixed, priors.names, np.array([[nominal[n] for n in
                                                                 priors.names]]))
    stepper = VBIStepper(bridge, template, road, 60.0 / 3.6, -1.5, 1, 1.0 / (FS * sub), sensors)
    obs = observed_on_grid(t, acc, 0.5, stepper.time_s[::sub][:-1])
    looped = LoopedModel(stepper, 1, fixed, priors, obs, res.noise_std_m_s2, opts.discount,
                         RECORD_SIGN, sub, kernel_floor=opts.kernel_floor)
    t0 = time.perf_counter()
    BootstrapFilter(looped, FilterOptions(n_particles=LOOP_PARTICLES,
                                          move_when="resampled")).run(np.random.default_rng(2))
    t_loop_subset = time.perf_counter() - t0
    t_loop = t_loop_subset * N_PARTICLES / LOOP_PARTICLES

    print(f"example bridge, 20 FE modes ({t_modes:.2f} s modal analysis), Model-1, "
          f"{obs.shape[0]} samples x {sub} Newmark substeps, {N_PARTICLES} particles")
    print(f"batched filter, one pass (+ re-simulation): {t_batched:8.2f} s wall, {c_batched:.2f} s CPU"
          f"   (target < 10 s)")
    print(f"default identification ({len(IdentifyOptions().anneal)} annealed passes + "
          "least-squares refinement and importance sampling): "
          f"{t_full:8.2f} s wall, {c_full:.2f} s CPU")
    print(f"per-particle loop, {LOOP_PARTICLES} particles: {t_loop_subset:8.2f} s -> "
          f"extrapolated linearly to {N_PARTICLES}: {t_loop:8.1f} s")
    print(f"speed-up batched / loop: {t_loop / t_batched:8.1f} x")
    err = {n: 100 * (res.mean[i] / truth[n] - 1) for i, n in enumerate(res.names)}
    print("one pass, errors vs truth (%):", {k: round(v, 2) for k, v in err.items()})
    err = {n: 100 * (full.mean[i] / truth[n] - 1) for i, n in enumerate(full.names)}
    print("default identification, errors vs truth (%):",
          {k: round(v, 2) for k, v in err.items()})


if __name__ == "__main__":
    main()
