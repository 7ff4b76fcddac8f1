"""Which vehicle parameters are identified, their nominal values and their default priors.

Parameter names are the vehicle-file keys of ``fe_update.vbi.vehicles`` (Model-1: the
``vbi-scenario.md`` keys, e.g. ``rear_suspension_N_m``). Aliases follow the project convention
of ``fe_update.vbi.vehicles.PARAMETER_ALIASES`` (seed thesis style: ``kv2`` rear suspension of
Model-1, ``kv21`` front-left suspension of Model-3).

What is identified (the rest is held at nominal values and reported as such):
- Model-1: per axle the sprung mass, the suspension stiffness and the suspension damping
  (6 parameters). Tyre stiffnesses and unsprung masses are fixed at nominal values.
- Model-2: per axle the suspension stiffness and damping; body properties, unsprung masses and
  tyres fixed.
- Model-3: the four suspension stiffnesses; body mass and inertias, dampers, unsprung masses
  and tyres fixed.

Nominal values not given by the workbook (only axle loads, spacing and track are weighed) are
the typical two-axle-truck values of :data:`TRUCK_DEFAULTS` (order of magnitude of the
heavy-vehicle data used by Law & Zhu 2004 and Deng & Cai 2010).
"""

from __future__ import annotations

import numpy as np

from fe_update.conventions import GRAVITY_M_S2
from fe_update.errors import InputError
from fe_update.identify.priors import ParameterPrior, PriorSet
from fe_update.scenario import vehicle_from_keys
from fe_update.vbi import vehicles as vbi_vehicles
from fe_update.vbi.vehicles import MODEL3_CORNERS

#: typical values for what a static weighing does not give (per axle unless per corner)
TRUCK_DEFAULTS = {
    "front_unsprung_mass_kg": 600.0,
    "rear_unsprung_mass_kg": 1000.0,
    "front_suspension_N_m": 4.0e5,
    "rear_suspension_N_m": 1.0e6,
    "front_suspension_damping_Ns_m": 1.0e4,
    "rear_suspension_damping_Ns_m": 2.0e4,
    "front_tyre_N_m": 1.75e6,
    "rear_tyre_N_m": 3.5e6,
}

IDENTIFIED = {
    1: ("front_sprung_mass_kg", "front_suspension_N_m", "front_suspension_damping_Ns_m",
        "rear_sprung_mass_kg", "rear_suspension_N_m", "rear_suspension_damping_Ns_m"),
    2: ("front_suspension_N_m", "front_suspension_damping_Ns_m", "rear_suspension_N_m",
        "rear_suspension_damping_Ns_m"),
    3: tuple(f"{c}_suspension_N_m" for c in MODEL3_CORNERS),
}

KIND = {1: "model1", 2: "model2", 3: "model3"}


def alias(vehicle_model: int, name: str) -> str:
    """Thesis-style symbol of a parameter (``kv2``...), or the name itself when there is none."""
    # Model-2 shares the Model-1 suspension keys, hence their symbols
    kind = "model1" if vehicle_model == 2 else KIND[vehicle_model]
    table = vbi_vehicles.PARAMETER_ALIASES.get(kind, {})
    inverse = {v: k for k, v in table.items()}
    return inverse.get(name, name)


def nominal_vehicle(vehicle_model: int, axle_spacing_m: float, track_width_m: float,
                    front_axle_load_kN: float, rear_axle_load_kN: float) -> dict[str, float]:
    """All keys of the chosen vehicle model, from a workbook ``vehicles`` row + defaults.

    Total axle mass = static axle load / g (g = 9.81 m/s2, as the VBI vehicles); the sprung
    mass is that minus the nominal unsprung mass.
    """
    d = TRUCK_DEFAULTS
    m_front = front_axle_load_kN * 1e3 / GRAVITY_M_S2
    m_rear = rear_axle_load_kN * 1e3 / GRAVITY_M_S2
    for lab, m, mu in (("front", m_front, d["front_unsprung_mass_kg"]),
                       ("rear", m_rear, d["rear_unsprung_mass_kg"])):
        if not m > 1.5 * mu:
            raise InputError(f"vehicles: {lab}_axle_load_kN = {m * GRAVITY_M_S2 / 1e3:g} is too "
                             f"small for a truck axle (unsprung mass alone {mu:g} kg); expected "
                             f"kN, e.g. 60")
    if vehicle_model == 1:
        out = dict(d)
        out.update(front_sprung_mass_kg=m_front - d["front_unsprung_mass_kg"],
                   rear_sprung_mass_kg=m_rear - d["rear_unsprung_mass_kg"],
                   axle_spacing_m=axle_spacing_m, track_width_m=track_width_m)
        return out
    if vehicle_model == 2:
        body_mass = m_front + m_rear - d["front_unsprung_mass_kg"] - d["rear_unsprung_mass_kg"]
        overhang = 1.0
        length = axle_spacing_m + 2 * overhang
        out = {k: v for k, v in d.items()}
        out.update(body_length_m=length, body_mass_kg_m=body_mass / length,
                   body_EI_Nm2=5.0e8, body_modes=1, front_axle_from_body_front_m=overhang,
                   axle_spacing_m=axle_spacing_m, track_width_m=track_width_m)
        return out
    if vehicle_model == 3:
        sprung = m_front + m_rear - d["front_unsprung_mass_kg"] - d["rear_unsprung_mass_kg"]
        a1 = sprung_cg_m(axle_spacing_m, m_front, m_rear)
        out = {"sprung_mass_kg": sprung,
               "pitch_inertia_kg_m2": sprung * a1 * (axle_spacing_m - a1),
               "roll_inertia_kg_m2": sprung * (0.5 * track_width_m) ** 2,
               "front_axle_to_cg_m": a1, "axle_spacing_m": axle_spacing_m,
               "track_width_m": track_width_m}
        for c in MODEL3_CORNERS:
            axle = c.split("_")[0]
            for key in ("unsprung_mass_kg", "suspension_N_m", "suspension_damping_Ns_m",
                        "tyre_N_m"):
                out[f"{c}_{key}"] = 0.5 * d[f"{axle}_{key}"]
        return out
    raise InputError(f"--vehicle-model {vehicle_model!r}: expected 1, 2 or 3")


def sprung_cg_m(axle_spacing_m: float, front_axle_mass_kg: float,
                rear_axle_mass_kg: float) -> float:
    """Distance (m) of the body's centre of gravity behind the front axle: the sprung shares
    of the weighed axle masses (less the typical unsprung masses) in static balance, so that
    the body and the unsprung masses give back the weighed loads."""
    d = TRUCK_DEFAULTS
    front = front_axle_mass_kg - d["front_unsprung_mass_kg"]
    rear = rear_axle_mass_kg - d["rear_unsprung_mass_kg"]
    return axle_spacing_m * rear / (front + rear)


def default_priors(vehicle_model: int, nominal: dict[str, float],
                   width: float = 0.5) -> PriorSet:
    """Priors of the identified parameters around their nominal values.

    Masses: uniform on ``nominal (1 -+ width/2)`` (the static weighing constrains them);
    stiffnesses and dampings: log-uniform on ``[nominal / (1 + width), nominal (1 + width)]``.
    ``width`` > 0 (default 0.5: masses +-25 %, stiffness/damping factor 1.5 either way).
    """
    if not 0.0 < width < 1.9:
        raise InputError(f"prior width = {width!r}: expected a number in (0, 1.9)")
    pri = []
    for name in IDENTIFIED[vehicle_model]:
        v = float(nominal[name])
        if name.endswith("_kg"):
            pri.append(ParameterPrior(name=name, lower=v * (1 - width / 2),
                                      upper=v * (1 + width / 2), scale="uniform"))
        else:
            pri.append(ParameterPrior(name=name, lower=v / (1 + width), upper=v * (1 + width),
                                      scale="log"))
    return PriorSet(parameters=tuple(pri))


def build_vehicles(vehicle_model: int, fixed: dict[str, float], names: list[str],
                   theta: np.ndarray):
    """Batched VBI vehicle from fixed values and per-particle parameters.

    theta : (n_particles, n_parameters) natural units, columns in ``names`` order.
    Returns a ``fe_update.vbi.vehicles.VehicleModel`` with n_batch = n_particles.
    """
    kw = dict(fixed)
    for j, n in enumerate(names):
        kw[n] = theta[:, j]
    return vehicle_from_keys(KIND[vehicle_model], kw)
