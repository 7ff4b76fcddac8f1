"""Numbers as an engineer writes them: one rule per quantity, for the HTML and the xlsx alike.

A :class:`Quantity` says how a kind of number is written: significant digits (frequencies 4,
moduli 4) or fixed decimals (percentages 2, MAC 3), its SI unit, and the unit it is shown in
on the page (moduli in GPa, stiffnesses in MN/m). The xlsx keeps the SI value at full precision
in the cell and gets the same digits as an Excel number format (:func:`excel_format`), so a
reader sees the page's digits and a formula gets every bit.

Column keys carry their unit by the project's naming convention (``measured_Hz``,
``error_pct``, ``E_Pa``, ``time_s``); :func:`quantity_of` reads it from there, so a table need
only name the exceptions.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


@dataclass(frozen=True)
class Quantity:
    """How one kind of number is written.

    ``unit``: the SI unit of the stored value ('' for a pure number); ``digits``: significant
    digits (``style="sig"``) or decimals (``"fixed"``); ``"int"`` writes a whole number;
    ``shown_unit`` and ``scale``: the unit on the page and the factor from the SI value to it.
    """

    unit: str = ""
    digits: int = 4
    style: str = "sig"
    shown_unit: str | None = None
    scale: float = 1.0

    @property
    def page_unit(self) -> str:
        return self.unit if self.shown_unit is None else self.shown_unit


FREQUENCY = Quantity("Hz", 4)
PERCENT = Quantity("%", 2, "fixed")
MODULUS = Quantity("Pa", 4, shown_unit="GPa", scale=1e-9)
STIFFNESS = Quantity("N/m", 4, shown_unit="MN/m", scale=1e-6)
DAMPING_COEFF = Quantity("N·s/m", 4, shown_unit="kN·s/m", scale=1e-3)
MASS = Quantity("kg", 4, shown_unit="t", scale=1e-3)
FORCE = Quantity("N", 4, shown_unit="kN", scale=1e-3)
MOMENT = Quantity("N·m", 4, shown_unit="kN·m", scale=1e-3)
LENGTH = Quantity("m", 4)
SPEED_KMH = Quantity("km/h", 1, "fixed")
TIME = Quantity("s", 4)
ACCELERATION = Quantity("m/s²", 4)
DENSITY = Quantity("kg/m³", 4)
AREA_MASS = Quantity("kg/m²", 4)
LINE_MASS = Quantity("kg/m", 4)
INERTIA = Quantity("kg·m²", 4)
LINE_INERTIA = Quantity("kg·m²/m", 4)
FLEXURAL_RIGIDITY = Quantity("N·m²", 4)
WAVENUMBER = Quantity("cycles/m", 4)
#: a peak deflection (m), shown in mm
DEFLECTION = Quantity("m", 4, shown_unit="mm", scale=1e3)
MAC = Quantity("", 3, "fixed")
RATIO = Quantity("", 4)
COUNT = Quantity("", 0, "int")

#: unit suffixes of column keys (the project's unit convention) -> quantity, first match
#: wins; the match is what :func:`label_of` cuts off and :func:`with_word` writes before
_UNITS = (
    (r"(_|\s|^)(Hz|hz)$", FREQUENCY), (r"(_pct|,?\s*%|\s*\bpct)$", PERCENT),
    (r"_Pa$", MODULUS), (r"_N_m$", STIFFNESS), (r"_Ns_m$", DAMPING_COEFF), (r"_kg$", MASS),
    (r"_kg_m3$", DENSITY), (r"_kg_m2$", AREA_MASS),
    (r"_kg_m$", LINE_MASS), (r"_Nm2$", FLEXURAL_RIGIDITY), (r"_kmh$", SPEED_KMH),
    (r"_m_s2$", ACCELERATION), (r"(_|, )s$", TIME), (r"_N$", FORCE), (r"_Nm$", MOMENT),
    (r"_cycles_m$", WAVENUMBER), (r"_m$", LENGTH),
)
_UNIT_SUFFIX = re.compile("|".join(f"(?:{p})" for p, _ in _UNITS))
#: column-key patterns -> quantity, first match wins
_SUFFIXES = ((r"inertia.*_kg_m2$", INERTIA), (r"polar_mass_kg_m$", LINE_INERTIA),
             (r"peak\w*_m$", DEFLECTION), *_UNITS,
             (r"^MAC|MAC\d*$|^MAC ", MAC))


def quantity_of(key: str, values=None) -> Quantity | None:
    """The quantity a column key names by its unit suffix; otherwise integers are counts,
    other numbers pure numbers (4 significant digits) and text None."""
    for pattern, q in _SUFFIXES:
        if re.search(pattern, str(key)):
            return q
    if values is None:
        return RATIO
    arr = np.asarray(values)
    if arr.dtype.kind in "iu":
        return COUNT
    return RATIO if arr.dtype.kind == "f" else None


def _decimals(v: float, q: Quantity) -> int | None:
    """Decimals that write ``v`` (already in the unit shown) with ``q``'s digits; None when
    it needs powers of ten (|v| >= 1e6 or < 1e-3 with significant digits)."""
    if q.style == "int":
        return 0
    if q.style == "fixed":
        return q.digits
    if v == 0:
        return q.digits - 1
    e = math.floor(math.log10(abs(v)))
    if e >= 6 or e < -3:
        return None
    return max(0, q.digits - 1 - e)


def format_value(v, q: Quantity | None) -> str:
    """``v`` (SI) as the page shows it: scaled to the shown unit, with the quantity's digits
    (powers of ten as ``2.288 × 10¹⁰``); text and missing values pass through."""
    if q is None or isinstance(v, (str, bool, np.bool_)) or v is None:
        return "" if v is None else str(v)
    v = float(v)
    if not math.isfinite(v):
        return "" if math.isnan(v) else str(v)
    v *= q.scale
    dec = _decimals(v, q)
    if dec is not None:
        return f"{v:,.{dec}f}".replace(",", " ") if abs(v) >= 1e4 else f"{v:.{dec}f}"
    mantissa, exp = f"{v:.{q.digits - 1}e}".split("e")
    return f"{mantissa} × 10{str(int(exp)).translate(_SUPERSCRIPT)}"


def excel_format(v, q: Quantity | None) -> str | None:
    """The Excel number format that shows the SI value ``v`` with ``q``'s digits (None: leave
    the cell's format alone)."""
    if q is None or isinstance(v, (str, bool, np.bool_)) or v is None:
        return None
    v = float(v)
    if not math.isfinite(v):
        return None
    if q.style == "int":
        return "0"
    if q.style == "fixed":
        return "0." + "0" * q.digits if q.digits else "0"
    dec = _decimals(v, Quantity(q.unit, q.digits))
    if dec is None:
        return "0." + "0" * (q.digits - 1) + "E+00"
    return "0." + "0" * dec if dec else "0"


def header(label: str, q: Quantity | None) -> str:
    """A column header with the unit shown on the page: ``measured (Hz)``."""
    unit = q.page_unit if q is not None else ""
    return f"{label} ({unit})" if unit else label


def with_word(key: str, word: str) -> str:
    """``key`` with ``word`` put before its unit suffix, so that the column keeps its quantity:
    ``with_word("deck.E_Pa", "lower")`` -> ``deck.E lower_Pa`` (shown ``deck.E lower (GPa)``)."""
    m = _UNIT_SUFFIX.search(str(key))
    cut = m.start() if m else len(str(key))
    return f"{str(key)[:cut]} {word}{str(key)[cut:]}"



def label_of(key: str) -> str:
    """A column key without its unit suffix, words apart: ``measured_Hz`` -> ``measured``."""
    text = _UNIT_SUFFIX.sub("", str(key))
    return text.replace("_", " ").strip()
