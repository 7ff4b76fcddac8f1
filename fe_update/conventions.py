"""Physical constants, sign conventions and the FE DOF layout: each defined once, here.

Gravity comes in two meanings, kept apart on purpose:

* :data:`GRAVITY_M_S2` (9.81 m/s²) is the gravitational acceleration acting on vehicles: the
  weight of a moving force (``shared/spec/vbi-scenario.md``: "its weight is mass_kg * 9.81 N"),
  the static wheel loads of the vehicle models and the axle masses derived from weighed axle
  loads. The contract fixes its value.
* :data:`STANDARD_GRAVITY_M_S2` (9.80665 m/s², exact) is the *unit* g of an accelerometer
  record (CGPM 1901; ISO 80000-3): a workbook with ``acceleration_unit = g`` is converted with it.

Signs: the bridge model is z up (FE shapes, workbook records, sensor direction ``Z``); the VBI
works with deflections positive DOWN (wheel forces push the deck down). A record is
:data:`RECORD_SIGN` times the VBI's downward acceleration.
"""

from __future__ import annotations

#: gravitational acceleration on vehicles, m/s² (value fixed by the VBI scenario contract)
GRAVITY_M_S2 = 9.81
#: standard gravity, m/s² per g: the unit of records in g (CGPM 1901; ISO 80000-3)
STANDARD_GRAVITY_M_S2 = 9.80665

#: record acceleration (z up) = RECORD_SIGN * VBI acceleration (down +)
RECORD_SIGN = -1.0

#: fraction of the sampling rate up to which a data logger's record is trusted: its
#: anti-alias filter passes up to about 0.4 fs (the highest measured mode the updating uses,
#: the top of ``fe-update oma``'s FE guide, the default cut-off of the identification's logger)
ANTIALIAS_FRACTION = 0.4



def kmh_to_m_s(speed_kmh):
    """Speed in m/s from km/h (divides by 3.6 exactly, so results keep their last bit)."""
    return speed_kmh / 3.6


#: FE degrees of freedom of every node, in global components, in this order
DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")
DOFS_PER_NODE = len(DOF_NAMES)
UX, UY, UZ, RX, RY, RZ = range(DOFS_PER_NODE)
