"""Operational modal analysis: modes from ambient records (pyOMA2 SSI-cov, FDD) and pairing."""

from fe_update.oma.guided import FEGuide, GuideSettings, fe_guide, guide_report
from fe_update.oma.identify import OMAResult, identify_modes, lowest_modes
from fe_update.oma.pairing import ModePairing, pair_modes
from fe_update.oma.selection import SelectionSettings
from fe_update.oma.synthetic import modal_forces_from_deck_loads, simulate_ambient

__all__ = [
    "FEGuide",
    "GuideSettings",
    "ModePairing",
    "OMAResult",
    "SelectionSettings",
    "fe_guide",
    "guide_report",
    "identify_modes",
    "lowest_modes",
    "modal_forces_from_deck_loads",
    "pair_modes",
    "simulate_ambient",
]
