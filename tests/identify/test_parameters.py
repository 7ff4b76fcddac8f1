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


def test_model3_corners_have_their_own_dampers():
    """Model-3's sampled corner dampers reach the vehicle keys corner by corner (reference:
    the sampled values), each with its own prior about half the axle's typical damper, each
    reported once as a nuisance parameter; the batched VBI vehicle builds from them."""
    import numpy as np

    from fe_update.identify.parameters import NUISANCE, Weighing, parameter_space
    from fe_update.identify.vehicle_params import TRUCK_DEFAULTS
    from fe_update.vbi.vehicles import MODEL3_CORNERS

    space = parameter_space(3, Weighing(60.0, 120.0, 4.5, 2.0))
    names = [f"{c}_suspension_damping_Ns_m" for c in MODEL3_CORNERS]
    assert set(names) <= set(space.names)
    for c, name in zip(MODEL3_CORNERS, names):
        prior = space.priors.parameters[space.names.index(name)]
        typical = 0.5 * TRUCK_DEFAULTS[f"{c.split('_')[0]}_suspension_damping_Ns_m"]
        assert np.sqrt(prior.lower * prior.upper) == pytest.approx(typical)
    theta = np.array([[p.lower + (p.upper - p.lower) * (0.1 + 0.2 * (j % 4))
                       for j, p in enumerate(space.priors.parameters)]])
    keys = space.vehicle_keys(theta)
    for name in names:
        assert keys[name] == pytest.approx(theta[0, space.names.index(name)])
    assert len({float(np.ravel(keys[n])[0]) for n in names}) == 4
    roles = dict(space.reported)
    assert [n for n, _ in space.reported].count(names[0]) == 1
    assert all(roles[n] == NUISANCE for n in names)
    assert space.vehicles(theta) is not None
