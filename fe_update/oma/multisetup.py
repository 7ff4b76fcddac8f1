"""Multi-setup OMA with pyOMA2's PreGER method (pre-global estimation, re-scaling).

pyOMA2's ``MultiSetup_PreGER`` + ``SSI_MS`` (Döhler & Mevel 2012, "Efficient multi-order
uncertainty computation for stochastic subspace identification"; Döhler, Reynders, Magalhaes,
Mevel, De Roeck & Cunha 2011, "Pre- and post-identification merging for multi-setup OMA")
scales each setup's observability matrix onto the reference sensors of the first setup
before ONE global system identification, so every pole carries a shape over all sensors.
The poles then go through the same automatic selection (and FE-guided recovery) as a single
setup (:mod:`fe_update.oma.selection`, :mod:`fe_update.oma.guided`). The merged sensor order
is pyOMA2's: the references, then each setup's roving sensors in setup order.
"""

from __future__ import annotations

import numpy as np

from fe_update.errors import InputError
from fe_update.oma.guided import GuideSettings, recover_guided_modes
from fe_update.oma.identify import (
    OMAResult,
    SingularValueSpectrum,
    StabilisationData,
    _band,
    _block_rows,
    _decimation_factors,
    _guide_index,
    quiet_pyoma,
)
from fe_update.oma.selection import Poles, SelectionSettings, real_normalise, select_modes


def merged_sensor_ids(setups) -> tuple[str, ...]:
    """References (first setup's order), then each setup's roving sensors."""
    refs = tuple(setups[0].reference_ids)
    roving = [s for st in setups for s in st.record.sensor_ids if s not in refs]
    return refs + tuple(roving)


def _datasets(setups) -> tuple[list[np.ndarray], list[list[int]], float]:
    """Per-setup arrays with the references first, their reference indices, and fs."""
    fs = {float(st.record.sampling_rate_hz) for st in setups}
    if len(fs) != 1:
        raise InputError(f"setups: sampling rates differ ({sorted(fs)} Hz); every setup must "
                         "be recorded at the same rate")
    refs = tuple(setups[0].reference_ids)
    data, ref_ind = [], []
    for st in setups:
        ids = list(st.record.sensor_ids)
        order = [ids.index(r) for r in refs] + [i for i, s in enumerate(ids) if s not in refs]
        arr = np.asarray(st.record.data, float)[:, order]
        data.append(arr - arr.mean(axis=0))
        ref_ind.append(list(range(len(refs))))
    return data, ref_ind, fs.pop()


def identify_multisetup(setups, *, guide_frequencies_hz=None, guide_shapes=None,
                        max_order: int = 60, order_step: int = 2,
                        settings: SelectionSettings | None = None,
                        guide_settings: GuideSettings | None = None) -> OMAResult:
    """Modes of a multi-setup test merged by PreGER.

    Args:
        setups: (n_setups,) :class:`fe_update.workbook.Setup`, at least two, same references.
        guide_frequencies_hz: optional (n_guide,) FE frequencies (band and labels).
        guide_shapes: optional (n_guide, n_merged) FE shapes at :func:`merged_sensor_ids`.
        max_order, order_step, settings, guide_settings: as :func:`identify_modes`.

    Returns:
        An :class:`OMAResult` whose ``sensor_ids`` are the merged sensors; ``spectrum`` is
        empty (no FDD over setups).
    """
    if len(setups) < 2:
        raise InputError(f"multi-setup OMA needs at least 2 setups, got {len(setups)}")
    data, ref_ind, fs = _datasets(setups)
    guide = None if guide_frequencies_hz is None else np.atleast_1d(
        np.asarray(guide_frequencies_hz, float))
    f_lo, f_hi = _band(None, guide, fs)
    from pyoma2.algorithms import SSI_MS  # here: pyOMA2 takes 0.7 s to import
    from pyoma2.setup.multi import MultiSetup_PreGER

    ms = MultiSetup_PreGER(fs=fs, ref_ind=ref_ind, datasets=data)
    with quiet_pyoma():
        for q in _decimation_factors(fs, f_hi):
            ms.decimate_data(q=q)
    fs_used = float(ms.fs)
    n_ref = len(ref_ind[0])
    br = _block_rows(fs_used, f_lo, n_ref, max_order)
    n_min = min(d.shape[0] for d in ms.datasets)
    if n_min < 10 * br:
        raise InputError(f"setups: the shortest record has {n_min} samples at {fs_used:g} Hz; "
                         f"expected at least {10 * br} for {br} block rows")
    max_order = min(int(max_order), br * n_ref)
    ssi = SSI_MS(name="SSIcov", method="cov", br=br, ordmax=max_order, step=order_step,
                 hc={"xi_max": 1.0, "mpc_lim": None, "mpd_lim": None, "CoV_max": None})
    ms.add_algorithms(ssi)
    with quiet_pyoma():
        ms.run_by_name("SSIcov")
    return _result(ms["SSIcov"].result, setups, order_step, guide, guide_shapes, settings,
                   guide_settings, fs_used, br, max_order, f_lo, f_hi)


def _result(res, setups, order_step, guide, guide_shapes, settings, guide_settings, fs_used,
            br, max_order, f_lo, f_hi) -> OMAResult:
    ids = merged_sensor_ids(setups)
    orders = np.arange(res.Fn_poles.shape[1]) * order_step
    fn = res.Fn_poles.T
    poles = Poles.from_order_arrays(orders, np.where((fn >= f_lo) & (fn <= f_hi), fn, np.nan),
                                    res.Xi_poles.T, np.transpose(res.Phi_poles, (1, 0, 2)))
    selection = select_modes(poles, n_orders=orders.size - 1, settings=settings)
    guided = np.zeros(selection.frequencies_hz.size, dtype=bool)
    if guide is not None and guide_shapes is not None:
        rec = recover_guided_modes(poles, selection, guide, np.asarray(guide_shapes, float),
                                   orders.size - 1, guide_settings)
        selection, guided = rec.selection, rec.guided
    n = selection.frequencies_hz.size
    return OMAResult(
        frequencies_hz=selection.frequencies_hz, damping_ratios=selection.damping_ratios,
        shapes=real_normalise(selection.shapes).reshape(-1, len(ids)), mpc=selection.mpc,
        sensor_ids=ids, fdd_frequencies_hz=np.full(n, np.nan),
        n_orders_present=selection.n_orders_present,
        guide_index=_guide_index(selection.frequencies_hz, guide), guided=guided,
        sampling_rate_hz=fs_used, block_rows=int(br), max_order=int(max_order),
        stabilisation=StabilisationData(
            orders=poles.orders, frequencies_hz=poles.frequencies_hz,
            damping_ratios=poles.damping_ratios, shapes=poles.shapes,
            physical=selection.physical, stable=selection.stable,
            mode_index=selection.mode_index),
        spectrum=SingularValueSpectrum(frequencies_hz=np.zeros(0),
                                       singular_values=np.zeros((0, 0))))
