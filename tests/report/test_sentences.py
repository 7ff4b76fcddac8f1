"""Summary sentences, checked against numbers worked out by hand from the inputs."""

from fe_update.report.sentences import identification_summary, parameter_sentence
from tests.report.test_browser import _identification_result


def test_axle_mass_sentence_adds_the_fixed_unsprung_mass():
    """Front axle: sprung 5400 kg + unsprung 600 kg = 6.00 t; std 108 kg / 6000 kg = 1.80 %.
    Rear: no unsprung mass given, 11 000 kg = 11.0 t, 220 / 11 000 = 2.00 %."""
    text = identification_summary(_identification_result())[0]
    assert text.startswith("The truck's front axle carries 6.00 t ± 1.80 % and its rear axle "
                           "11.0 t ± 2.00 %")


def test_parameter_sentence_names_changes_and_unidentifiable_ones():
    rows = [{"key": "deck.E_Pa", "change_pct": -12.0, "identifiable": True,
             "linearised_std_pct": 1.2},
            {"key": "girder.E_Pa", "change_pct": 8.004, "identifiable": True,
             "linearised_std_pct": 0.8},
            {"key": "bearings.vertical_N_m", "change_pct": 0.17, "identifiable": False,
             "linearised_std_pct": 3.6}]
    assert parameter_sentence(rows) == (
        "Deck E was lowered 12.00 % and girder E was raised 8.00 %; bearing vertical stiffness "
        "(raised 0.17 %) is not identifiable from these modes (linearised std 3.60 %).")
