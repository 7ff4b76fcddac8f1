"""The weighing behind the default identification (``fe_update.identify.parameters``)."""

from __future__ import annotations

import pytest

from fe_update.identify.record_identification import weighing_of
from fe_update.identify.vehicle_params import nominal_vehicle


@pytest.mark.parametrize("model", [1, 3])
def test_weighing_of_the_nominal_truck_is_the_workbook_row(model):
    """Reference: the workbook's ``vehicles`` row itself (62 / 120 kN, 4.5 m, 2.0 m). The
    nominal truck built from it and read back as a weighing gives the same loads to 1e-9
    relative (a Model-3 centre of gravity from total instead of sprung axle masses came back
    0.9 % off, nearly one weighing std)."""
    w = weighing_of(model, nominal_vehicle(model, 4.5, 2.0, 62.0, 120.0))
    assert w.front_axle_load_kN == pytest.approx(62.0, rel=1e-9)
    assert w.rear_axle_load_kN == pytest.approx(120.0, rel=1e-9)
    assert (w.axle_spacing_m, w.track_width_m) == (4.5, 2.0)
