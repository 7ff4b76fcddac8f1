"""The two-axle example truck of the DAF tests (Model-1 keys of studies/span_speed_model1.toml:
Law & Zhu 2004's parameters split per axle, docs/daf-study-format.md)."""

MODEL1 = {"type": "model1", "speed_kmh": 60.0, "axle_spacing_m": 4.27,
          "front_sprung_mass_kg": 7000.0, "front_unsprung_mass_kg": 1500.0,
          "front_suspension_N_m": 2.47e6, "front_suspension_damping_Ns_m": 3.0e4,
          "front_tyre_N_m": 3.74e6, "rear_sprung_mass_kg": 10735.0,
          "rear_unsprung_mass_kg": 1000.0, "rear_suspension_N_m": 4.23e6,
          "rear_suspension_damping_Ns_m": 4.0e4, "rear_tyre_N_m": 4.6e6}
