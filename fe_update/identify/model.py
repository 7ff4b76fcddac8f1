"""State-space model of vehicle parameter identification (the *model* of the particle filter).

Augmented state of particle i: the static vehicle parameters ``theta_i`` (kept in internal
coordinates ``z_i``: log for positive parameters) together with its own coupled VBI state
(bridge modal coordinates + vehicle DOFs). All N particles advance together through one batched
:class:`fe_update.vbi.VBIStepper` whose vehicle batch holds one parameter set per particle.

- initial law: ``theta ~`` prior (uniform / log-uniform), VBI state = static equilibrium;
- transition: Liu-West kernel shrinkage of ``z`` (artificial parameter evolution, Liu & West
  2001), then one Newmark step of every particle's VBI state with its own parameters;
- observation: bridge accelerations at the sensors with independent Gaussian noise,
  ``y_k = h_k(x) + e_k``, ``e_k ~ N(0, diag(sigma^2))``.

The same object exposes ``take`` (ancestor re-indexing), ``summary`` (parameters in natural
units for the recorders) and ``vanish_hint`` (what to do when every weight vanishes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fe_update.identify.kernels import (
    gaussian_log_likelihood,
    liu_west_move,
    shrinkage_from_discount,
)
from fe_update.identify.priors import PriorSet
from fe_update.identify.vehicle_params import build_vehicles
from fe_update.vbi.solver import VBIState, VBIStepper


@dataclass(frozen=True)
class VehicleParticles:
    """Particle cloud: z (N, p) internal parameters, the batched VBI state, the stepper that
    carries the particles' vehicles, and the last predicted sensor accelerations (N, s) m/s2
    in the RECORD sign convention (see :data:`fe_update.conventions.RECORD_SIGN`)."""

    z: np.ndarray
    state: VBIState
    stepper: VBIStepper
    acc: np.ndarray


class VehicleParameterModel:
    """Bootstrap-PF model over static vehicle parameters (see module docstring).

    Parameters
    ----------
    stepper : a VBIStepper built for the passage (bridge, road, speed, lane, direction,
        dt = 1/fs, stations = sensor positions); its own vehicle is only a template: every
        particle gets its parameters through ``stepper.with_vehicle``.
    vehicle_model : 1, 2 or 3; fixed : the vehicle keys held at nominal values.
    priors : PriorSet of the identified parameters (names = vehicle keys).
    observed : (n_steps, n_sensors) measured accelerations at the stepper's time levels.
    sigma : (n_sensors,) noise standard deviations, m/s2.
    discount : Liu-West discount factor delta (a = (3 delta - 1) / (2 delta)).
    record_sign : factor from the VBI's downward-positive acceleration to the record's sign.
    outlier_sigma : gross-error guard: a particle whose RMS standardised residual over the
        sensors exceeds this at a step gets zero weight (truncated Gaussian likelihood), so a
        record that no particle can explain (wrong units, sensor or entry time) ends in a
        ModelError instead of a meaningless posterior.
    kernel_floor : floor of the Liu-West kernel std in internal coordinates (see
        :func:`~fe_update.identify.kernels.liu_west_move`; 0.01 = 1 % for log coordinates).
    proposal : None (initial draw from the prior) or ``(mean (p,), cov (p, p))`` of a Gaussian
        initial proposal in internal coordinates, corrected by importance weights.
    substeps : Newmark steps of the stepper per observation (its dt is the record's dt /
        substeps, so observation k is stepper level ``k * substeps``).
    """

    def __init__(self, stepper: VBIStepper, vehicle_model: int, fixed: dict, priors: PriorSet,
                 observed: np.ndarray, sigma: np.ndarray, discount: float = 0.98,
                 record_sign: float = -1.0, substeps: int = 1, outlier_sigma: float = 30.0,
                 kernel_floor: float = 0.0, proposal=None):
        self.stepper = stepper
        self.vehicle_model = vehicle_model
        self.fixed = dict(fixed)
        self.priors = priors
        self.observed = np.asarray(observed, float)
        self.sigma = np.asarray(sigma, float)
        self.shrink = shrinkage_from_discount(discount)
        self.record_sign = float(record_sign)
        self.substeps = int(substeps)
        self.outlier_sigma = float(outlier_sigma)
        self.kernel_floor = float(kernel_floor)
        self.proposal = proposal
        self.n_steps = int(self.observed.shape[0])
        self.summary_names = tuple(priors.names)

    # -- initial law -------------------------------------------------------------------------
    def initial(self, n: int, rng: np.random.Generator) -> VehicleParticles:
        """Draws from the prior, or from the Gaussian proposal (internal coordinates) when one
        is given; see :meth:`initial_log_weights`."""
        if self.proposal is None:
            z = self.priors.to_internal(self.priors.sample(n, rng))
        else:
            mean, cov = self.proposal
            z = mean + rng.standard_normal((n, mean.size)) @ np.linalg.cholesky(cov).T
        stepper = self._stepper_for(self.priors.to_natural(z))
        return VehicleParticles(z, stepper.initial_state(), stepper,
                                np.zeros((n, self.observed.shape[1])))

    def initial_log_weights(self, p: VehicleParticles) -> np.ndarray:
        """Importance weights of the initial draw: 0 for prior draws, ``log pi_0(z) - log q(z)``
        for proposal draws (the filter then still targets the posterior of the prior)."""
        if self.proposal is None:
            return np.zeros(p.z.shape[0])
        mean, cov = self.proposal
        d = p.z - mean
        chol = np.linalg.cholesky(cov)
        u = np.linalg.solve(chol, d.T).T
        log_q = -0.5 * np.sum(u * u, axis=1) - np.sum(np.log(np.diag(chol)))
        return self.priors.log_density_internal(p.z) - log_q

    def _stepper_for(self, theta: np.ndarray) -> VBIStepper:
        vehicles = build_vehicles(self.vehicle_model, self.fixed, self.priors.names, theta)
        return self.stepper.with_vehicle(vehicles)

    # -- transition --------------------------------------------------------------------------
    def move(self, p: VehicleParticles, weights: np.ndarray,
             rng: np.random.Generator) -> VehicleParticles:
        """Liu-West shrinkage jitter of the parameters; the VBI state is kept (augmented-state
        approximation: the new parameters continue from the particle's current motion; shifting
        the vehicle DOFs to keep absolute positions continuous was tried and identified worse).
        """
        z = liu_west_move(p.z, weights, self.shrink, rng, self.kernel_floor)
        return VehicleParticles(z, p.state, self._stepper_for(self.priors.to_natural(z)), p.acc)

    def propagate(self, p: VehicleParticles, k: int, rng: np.random.Generator
                  ) -> VehicleParticles:
        """VBI state to observation k (k = 0: the initial static equilibrium)."""
        state = p.state
        if k == 0:
            out = p.stepper.output(state, 0)
        else:
            for j in range((k - 1) * self.substeps, k * self.substeps):
                state, out = p.stepper.step(state, j)
        return VehicleParticles(p.z, state, p.stepper, self.record_sign * out.acc_m_s2)

    # -- observation -------------------------------------------------------------------------
    def log_likelihood(self, p: VehicleParticles, k: int) -> np.ndarray:
        ll = gaussian_log_likelihood(p.acc, self.observed[k], self.sigma)
        z2 = np.mean(((p.acc - self.observed[k]) / self.sigma) ** 2, axis=1)
        # the posterior is zero where the prior is: moved particles outside the bounds die
        inside = np.isfinite(self.priors.log_density_internal(p.z))
        return np.where((z2 <= self.outlier_sigma**2) & inside, ll, -np.inf)

    # -- bookkeeping -------------------------------------------------------------------------
    def take(self, p: VehicleParticles, ancestors: np.ndarray) -> VehicleParticles:
        return VehicleParticles(p.z[ancestors], p.state.take(ancestors),
                                p.stepper.take(ancestors), p.acc[ancestors])

    def summary(self, p: VehicleParticles) -> np.ndarray:
        """(N, p) parameters in natural units."""
        return self.priors.to_natural(p.z)

    def vanish_hint(self, k: int) -> str:
        t = self.stepper.time_s[k * self.substeps]
        return (f"t = {t:.3f} s after entry; the measured accelerations cannot be explained by "
                f"any particle: widen the prior range, raise the noise level (noise_ratio or "
                f"noise_std), or check the sensor positions, the acceleration units (m/s2 vs g) "
                f"and the run's entry_time_s, speed and direction")
