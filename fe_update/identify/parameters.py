"""What the default (SMC) identification samples, its priors, and how a sample becomes a truck.

A weighing gives each axle's static load, i.e. its total mass ``load / g``; it does not say
how that mass splits into sprung and unsprung parts, nor what the tyres are. So the sampler
works with the AXLE MASS (prior: normal about ``load / g`` with the weighing uncertainty,
default 1 % std, truncated at +-5 std) and the UNSPRUNG MASS (uniform on 0.5-1.5 x the
typical value), and every truck it simulates honours ``sprung + unsprung = load / g`` up to
that uncertainty. Tyre stiffnesses (log-uniform, factor ``tyre_factor`` either way of the
typical value) are nuisance parameters identified with the rest; suspension stiffnesses and
dampers are log-uniform, factor ``1 + prior_width`` either way of the typical values.

- Model-1 (10 sampled): per axle: axle mass, unsprung mass, suspension stiffness, suspension
  damping, tyre stiffness. Reported: sprung mass (axle - unsprung), stiffness, damping
  (the thesis's six), then the nuisance ones.
- Model-3 (14 sampled): the four corner suspension stiffnesses (reported) and the four
  corner dampers (nuisance: a truck's left and right dampers need not be alike, and an
  asymmetry held equal would be pushed into the stiffnesses), per axle one tyre stiffness
  and one unsprung mass for both corners, and the two axle masses (which fix the body
  mass); the centre of gravity comes from the weighing (:func:`model3_cg_m`), pitch and
  roll inertias are the rigid-body estimates of
  :func:`~fe_update.identify.vehicle_params.nominal_vehicle` for the sampled body mass (not
  identified: stated in the report).

Shapes: batch axis first, ``theta (n, n_sampled)`` in natural units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fe_update.conventions import GRAVITY_M_S2
from fe_update.errors import InputError
from fe_update.identify.priors import ParameterPrior, PriorSet
from fe_update.identify.vehicle_params import KIND, TRUCK_DEFAULTS, alias, sprung_cg_m
from fe_update.scenario import vehicle_from_keys
from fe_update.vbi.vehicles import MODEL3_CORNERS

AXLES = ("front", "rear")
#: role of a reported parameter in the report
IDENTIFIED, NUISANCE, WEIGHED = "identified", "nuisance (identified)", "weighed (constraint)"


@dataclass(frozen=True)
class Weighing:
    """The workbook's ``vehicles`` row: static axle loads (kN), axle spacing and track (m)."""

    front_axle_load_kN: float
    rear_axle_load_kN: float
    axle_spacing_m: float
    track_width_m: float

    def axle_mass_kg(self, axle: str) -> float:
        return getattr(self, f"{axle}_axle_load_kN") * 1e3 / GRAVITY_M_S2


@dataclass(frozen=True)
class ParameterSpace:
    """Sampled parameters (priors, in order), the map to vehicle keys and what is reported.

    vehicle_model : 1 or 3; priors : PriorSet of the sampled parameters; weighing : the
    constraint's data; reported : (name, role) in report order (vehicle keys, plus the
    sampled axle masses).
    """

    vehicle_model: int
    priors: PriorSet
    weighing: Weighing
    reported: tuple[tuple[str, str], ...]

    @property
    def names(self) -> list[str]:
        return self.priors.names

    def columns(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        """Sampled values by name, (n,) each."""
        return {n: theta[:, j] for j, n in enumerate(self.names)}

    def vehicle_keys(self, theta: np.ndarray) -> dict:
        """Every key of the vehicle model, per-sample arrays (n,) where they vary."""
        c = self.columns(np.atleast_2d(theta))
        if self.vehicle_model == 1:
            return _model1_keys(c, self.weighing)
        return _model3_keys(c, self.weighing)

    def vehicles(self, theta: np.ndarray):
        """Batched VBI vehicle (n members) of the samples theta (n, p)."""
        return vehicle_from_keys(KIND[self.vehicle_model], self.vehicle_keys(theta))

    def report_values(self, theta: np.ndarray) -> np.ndarray:
        """(n, n_reported) values of the reported parameters."""
        keys = self.vehicle_keys(theta)
        c = self.columns(np.atleast_2d(theta))
        n = np.atleast_2d(theta).shape[0]
        return np.column_stack([np.broadcast_to(c[k] if k in c else keys[k], (n,))
                                for k, _ in self.reported])

    def aliases(self) -> tuple[str, ...]:
        return tuple(alias(self.vehicle_model, n) for n, _ in self.reported)


def _model1_keys(c: dict, w: Weighing) -> dict:
    out = {"axle_spacing_m": w.axle_spacing_m, "track_width_m": w.track_width_m}
    for a in AXLES:
        out[f"{a}_sprung_mass_kg"] = c[f"{a}_axle_mass_kg"] - c[f"{a}_unsprung_mass_kg"]
        for k in ("unsprung_mass_kg", "suspension_N_m", "suspension_damping_Ns_m", "tyre_N_m"):
            out[f"{a}_{k}"] = c[f"{a}_{k}"]
    return out


def _model3_keys(c: dict, w: Weighing) -> dict:
    spacing, track = w.axle_spacing_m, w.track_width_m
    sprung = (c["front_axle_mass_kg"] + c["rear_axle_mass_kg"]
              - 2 * c["front_unsprung_mass_kg"] - 2 * c["rear_unsprung_mass_kg"])
    a1 = model3_cg_m(w)
    out = {"sprung_mass_kg": sprung, "pitch_inertia_kg_m2": sprung * a1 * (spacing - a1),
           "roll_inertia_kg_m2": sprung * (0.5 * track) ** 2, "front_axle_to_cg_m": a1,
           "axle_spacing_m": spacing, "track_width_m": track}
    for corner in MODEL3_CORNERS:
        a = corner.split("_")[0]
        out[f"{corner}_suspension_N_m"] = c[f"{corner}_suspension_N_m"]
        out[f"{corner}_suspension_damping_Ns_m"] = c[f"{corner}_suspension_damping_Ns_m"]
        out[f"{corner}_unsprung_mass_kg"] = c[f"{a}_unsprung_mass_kg"]
        out[f"{corner}_tyre_N_m"] = c[f"{a}_tyre_N_m"]
    return out


def model3_cg_m(w: Weighing) -> float:
    """Distance (m) of the body's centre of gravity behind the front axle, from the weighed
    axle loads (:func:`~fe_update.identify.vehicle_params.sprung_cg_m`; one number for the
    whole batch: the VBI takes the geometry as common to it)."""
    return sprung_cg_m(w.axle_spacing_m, w.axle_mass_kg("front"), w.axle_mass_kg("rear"))


def _log_prior(name, centre, factor):
    return ParameterPrior(name=name, lower=centre / factor, upper=centre * factor, scale="log")


def _axle_mass_prior(name, mass, weighing_error):
    std = weighing_error * mass
    return ParameterPrior(name=name, lower=mass - 5 * std, upper=mass + 5 * std,
                          scale="normal", mean=mass, std=std)


def _unsprung_prior(name, typical, per_corner):
    centre = 0.5 * typical if per_corner else typical
    return ParameterPrior(name=name, lower=0.5 * centre, upper=1.5 * centre)


def parameter_space(vehicle_model: int, weighing: Weighing, prior_width: float = 0.5,
                    weighing_error: float = 0.01, tyre_factor: float = 1.5) -> ParameterSpace:
    """The sampled parameters and priors of the module docstring."""
    if vehicle_model not in (1, 3):
        raise InputError(f"--vehicle-model {vehicle_model}: the SMC identification covers "
                         f"Model-1 and Model-3 (use --method bootstrap for Model-2)")
    d, f = TRUCK_DEFAULTS, 1.0 + prior_width
    m3 = vehicle_model == 3
    half = 0.5 if m3 else 1.0
    pri, reported = [], []
    if m3:
        for corner in MODEL3_CORNERS:
            a = corner.split("_")[0]
            pri.append(_log_prior(f"{corner}_suspension_N_m", half * d[f"{a}_suspension_N_m"], f))
            reported.append((f"{corner}_suspension_N_m", IDENTIFIED))
        for corner in MODEL3_CORNERS:
            a = corner.split("_")[0]
            pri.append(_log_prior(f"{corner}_suspension_damping_Ns_m",
                                  half * d[f"{a}_suspension_damping_Ns_m"], f))
    for a in AXLES:
        pri.append(_axle_mass_prior(f"{a}_axle_mass_kg", weighing.axle_mass_kg(a),
                                    weighing_error))
        pri.append(_unsprung_prior(f"{a}_unsprung_mass_kg", d[f"{a}_unsprung_mass_kg"], m3))
        if not m3:
            pri.append(_log_prior(f"{a}_suspension_N_m", d[f"{a}_suspension_N_m"], f))
            pri.append(_log_prior(f"{a}_suspension_damping_Ns_m",
                                  d[f"{a}_suspension_damping_Ns_m"], f))
        pri.append(_log_prior(f"{a}_tyre_N_m", half * d[f"{a}_tyre_N_m"], tyre_factor))
    if not m3:
        for a in AXLES:
            reported += [(f"{a}_sprung_mass_kg", IDENTIFIED), (f"{a}_suspension_N_m", IDENTIFIED),
                         (f"{a}_suspension_damping_Ns_m", IDENTIFIED)]
    if m3:
        reported += [(f"{c}_suspension_damping_Ns_m", NUISANCE) for c in MODEL3_CORNERS]
    for a in AXLES:
        reported += [(f"{a}_unsprung_mass_kg", NUISANCE), (f"{a}_tyre_N_m", NUISANCE)]
    reported += [(f"{a}_axle_mass_kg", WEIGHED) for a in AXLES]
    return ParameterSpace(vehicle_model, PriorSet(parameters=tuple(pri)), weighing,
                          tuple(reported))
