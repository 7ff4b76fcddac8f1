"""Numbers as an engineer writes them: digits per quantity, units in headers, Excel formats."""

import openpyxl
import pandas as pd
import pytest

from fe_update.report import kit, numbers
from fe_update.report.numbers import FREQUENCY, MAC, MODULUS, PERCENT, STIFFNESS


@pytest.mark.parametrize("value, q, text", [
    (4.1634217, FREQUENCY, "4.163"), (12.34567, FREQUENCY, "12.35"), (0.8123456, FREQUENCY,
                                                                      "0.8123"),
    (0.000931906, PERCENT, "0.00"), (-12.0002, PERCENT, "-12.00"), (5.275, PERCENT, "5.28"),
    (2.28812e10, MODULUS, "22.88"), (9.015e8, STIFFNESS, "901.5"), (0.999987, MAC, "1.000"),
    (123456.7, FREQUENCY, "123 457"), (3.2e-7, FREQUENCY, "3.200 × 10⁻⁷"),
    (0.001772, numbers.DEFLECTION, "1.772"), (40.0, numbers.SPEED_KMH, "40.0"),
    (100.0, numbers.SPEED_KMH, "100.0"),
])
def test_digits_per_quantity(value, q, text):
    """Reference: the numbers written by hand with the rule of the issue (frequencies and
    moduli 4 significant digits, percentages 2 decimals; moduli in GPa, stiffness in MN/m)."""
    assert numbers.format_value(value, q) == text


@pytest.mark.parametrize("key, q", [("measured_Hz", FREQUENCY), ("updated_error_pct", PERCENT),
                                    ("deck.E_Pa", MODULUS), ("bearings.vertical_N_m", STIFFNESS),
                                    ("MAC updated", MAC), ("MAC3", MAC),
                                    ("pitch_inertia_kg_m2", numbers.INERTIA),
                                    ("added_mass_kg_m2", numbers.AREA_MASS),
                                    ("mass_kg_m", numbers.LINE_MASS),
                                    ("polar_mass_kg_m", numbers.LINE_INERTIA),
                                    ("EI_Nm2", numbers.FLEXURAL_RIGIDITY),
                                    ("static_peak_Nm", numbers.MOMENT),
                                    ("band_cycles_m", numbers.WAVENUMBER),
                                    ("static_peak_m", numbers.DEFLECTION),
                                    ("midspan_peak_mean_m", numbers.DEFLECTION)])
def test_quantity_from_the_key_convention(key, q):
    """Reference: the project's unit suffixes, written by hand; a pitch inertia (kg·m²) was
    shown as a mass per area (kg/m²) and a mass per length as a length."""
    assert numbers.quantity_of(key) == q


def test_html_headers_carry_units_and_xlsx_keeps_full_precision(tmp_path):
    """Headers show the unit on the page; the xlsx cell holds the exact float and the number
    format gives the page's digits (reference: the values written and openpyxl's reading)."""
    df = pd.DataFrame({"mode": [1, 2], "measured_Hz": [4.16342171, 12.3456789],
                       "error_pct": [0.000931906, -12.0002], "deck.E_Pa": [2.28812345e10] * 2})
    page = kit.html_table(df)
    for head in ("<th>measured (Hz)</th>", "<th>error (%)</th>", "<th>deck.E (GPa)</th>"):
        assert head in page
    assert "<td>4.163</td>" in page and "<td>-12.00</td>" in page and "<td>22.88</td>" in page
    path = kit.write_xlsx(tmp_path / "n.xlsx", {"t": df})
    ws = openpyxl.load_workbook(path)["t"]
    assert ws["B2"].value == 4.16342171 and ws["B2"].number_format == "0.000"
    assert ws["B3"].number_format == "0.00"
    assert ws["C2"].value == 0.000931906 and ws["C2"].number_format == "0.00"
    assert ws["D2"].value == 2.28812345e10 and ws["D2"].number_format == "0.000E+00"
    assert ws["A2"].number_format == "0"


@pytest.mark.parametrize("key, word, out, shown", [
    ("deck.E_Pa", "lower", "deck.E lower_Pa", "deck.E lower (GPa)"),
    ("bearings.vertical_N_m", "optimum", "bearings.vertical optimum_N_m",
     "bearings.vertical optimum (MN/m)"),
    ("ratio", "upper", "ratio upper", "ratio upper"),
])
def test_a_word_goes_before_the_unit_suffix(key, word, out, shown):
    """Reference: the keys written by hand. A header read "bearings.vertical N m lower" (as if
    N·m) when the word followed the unit suffix."""
    assert numbers.with_word(key, word) == out
    assert numbers.header(numbers.label_of(out), numbers.quantity_of(out)) == shown


@pytest.mark.parametrize("key", ["measured_Hz", "x Hz", "error_pct", "max |error| %",
                                 "change pct", "deck.E_Pa", "k_N_m", "c_Ns_m", "m_kg",
                                 "rho_kg_m3", "mu_kg_m2", "v_kmh", "a_m_s2", "t_s", "t, s",
                                 "F_N", "L_m", "m_kg_m", "EI_Nm2", "pitch_inertia_kg_m2",
                                 "M_Nm", "band_cycles_m"])
def test_the_word_keeps_every_suffix_quantity(key):
    """Every unit suffix of the key convention (one per quantity, written by hand): the key
    with a word added names the same quantity, and its label is the key's label and the
    word."""
    out = numbers.with_word(key, "lower")
    assert numbers.quantity_of(out) == numbers.quantity_of(key) != numbers.RATIO
    assert numbers.label_of(out) == numbers.label_of(key) + " lower"
