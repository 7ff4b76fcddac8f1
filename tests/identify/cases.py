"""Shared simulated cases of the identification tests (the generator side of the truth)."""

from __future__ import annotations

import numpy as np

from fe_update.vbi import build_road, iso8608_profiles

FS = 200.0
#: true / nominal factors of the simulated truck (nominal = prior centre from the weighing)
MODEL1_FACTORS = {"front_sprung_mass_kg": 1.08, "rear_sprung_mass_kg": 0.93,
                  "front_suspension_N_m": 1.20, "rear_suspension_N_m": 0.85,
                  "front_suspension_damping_Ns_m": 0.90, "rear_suspension_damping_Ns_m": 1.15}


def rough_road(seed, length_m, tracks=1):
    """ISO 8608 class B deck roughness, wavelengths >= 0.5 m, over the bridge and approaches."""
    x = np.arange(-50.0, length_m + 60.0, 0.05)
    g = np.random.default_rng(seed)
    left = iso8608_profiles(x, "B", g, 1, band=(0.05, 2.0))
    right = iso8608_profiles(x, "B", g, 1, band=(0.05, 2.0)) if tracks == 2 else None
    return build_road(x, None, left, right, 1)


def true_truck(nominal, factors):
    truth = dict(nominal)
    for k, f in factors.items():
        truth[k] = nominal[k] * f
    return truth


def errors_pct(res, truth):
    """Relative errors (%) of the result's parameters that the truth holds (the weighed axle
    masses of the default method are sprung + unsprung)."""
    full = dict(truth)
    for a in ("front", "rear"):
        if f"{a}_sprung_mass_kg" in truth:
            full[f"{a}_axle_mass_kg"] = truth[f"{a}_sprung_mass_kg"] + truth[f"{a}_unsprung_mass_kg"]
    return {n: 100.0 * (res.mean[i] / full[n] - 1.0) for i, n in enumerate(res.names)
            if n in full}
