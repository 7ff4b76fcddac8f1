"""Test vehicles shared by the VBI and DAF tests (representative trucks, not identified data)."""

#: a heavy two-axle Model-1 truck (the scenario examples' truck)
MODEL1_KEYS = {
    "front_sprung_mass_kg": 5800.0, "front_unsprung_mass_kg": 700.0,
    "front_suspension_N_m": 1.5e6, "front_suspension_damping_Ns_m": 1.0e4,
    "front_tyre_N_m": 3.5e6, "rear_sprung_mass_kg": 11000.0, "rear_unsprung_mass_kg": 1000.0,
    "rear_suspension_N_m": 3.0e6, "rear_suspension_damping_Ns_m": 2.0e4, "rear_tyre_N_m": 7.0e6,
    "axle_spacing_m": 4.5, "track_width_m": 2.0,
}

#: Model-3 corners (unsprung mass kg, suspension N/m, damper N s/m, tyre N/m)
CORNERS = {"front_left": (350.0, 8e5, 6e3, 1.75e6), "front_right": (350.0, 9e5, 6e3, 1.75e6),
           "rear_left": (500.0, 1.6e6, 1.2e4, 3.5e6), "rear_right": (500.0, 1.5e6, 1.2e4, 3.5e6)}


def model3_keys(corners=None, **rigid) -> dict:
    """Model-3 keys: the rigid body (defaults: a 16.8 t truck, 4.5 m axles, 2 m track;
    ``rigid`` overrides) and the four corners (``corners`` as :data:`CORNERS`)."""
    keys = {"sprung_mass_kg": 16800.0, "pitch_inertia_kg_m2": 6.0e4,
            "roll_inertia_kg_m2": 1.2e4, "front_axle_to_cg_m": 2.9, "axle_spacing_m": 4.5,
            "track_width_m": 2.0, **rigid}
    for c, (mu, ks, cs, kt) in (corners or CORNERS).items():
        keys.update({f"{c}_unsprung_mass_kg": mu, f"{c}_suspension_N_m": ks,
                     f"{c}_suspension_damping_Ns_m": cs, f"{c}_tyre_N_m": kt})
    return keys
