"""The identification studies report the default tempered SMC beside the thesis's bootstrap
filter (issue 11, item 3) on the same simulated record."""

from __future__ import annotations

import pytest

from fe_update.identify.studies import run_study
from fe_update.report.identify_studies import write_studies


@pytest.mark.slow
def test_noise_study_reports_both_methods_against_the_truth(tmp_path):
    """Reference: the study's truth (``TRUE_FACTORS`` of the nominal truck, which its record
    generator drives over the beam). One noise setting, both methods: one row each, sprung
    masses within 3 % of the truth for both (the weighing constrains smc, the record
    bootstrap), and the report writes one two-panel plot and the table.

    Not an acceptance test: the studies' records come from our own VBI (the bootstrap
    filter's own chain); the acceptance on independent records is test_acceptance.py."""
    table = run_study("noise", settings=[0.05])
    assert list(table["method"]) == ["smc", "bootstrap"]
    assert list(table["particles"]) == [400, 1000]
    for col in ("front_sprung_mass_kg_err_pct", "rear_sprung_mass_kg_err_pct"):
        assert table[col].abs().max() < 3.0, table[col]
    assert (table["max_abs_err_pct"] < 30.0).all(), table["max_abs_err_pct"]
    write_studies({"noise": table}, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["studies.xlsx", "study_noise.png"]
