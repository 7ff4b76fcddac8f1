"""FE-guided recovery of weak or close modes from the stabilisation diagram.

The automatic selection (:mod:`fe_update.oma.selection`) works without a model; it loses a
mode whose column is short (weakly excited: a node line under the wheel paths) or that the
clustering merged with a neighbour 1-3 % away. An FE model of the bridge knows which shapes to
expect. For every guide (FE) mode that no selected mode matches, the physical poles within
``freq_tolerance`` of its frequency whose shape resembles it (MAC >= ``min_mac``) more than any
other guide shape are collected; poles of a selected mode that is itself another guide mode's
match may be taken (a merged column is split). If they appear at ``min_order_fraction`` of the
model orders, they are a mode. This is the manual practice of picking a stabilisation diagram
with the FE shapes at hand (e.g. Brincker & Ventura 2015, *Introduction to Operational Modal
Analysis*, §11.4; Magalhaes & Cunha 2011 on automated tracking with reference shapes), made
automatic. The measured frequency is the median of the poles' own frequencies: the guide
decides only which poles belong together, never the value reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from fe_update.oma.selection import (
    Poles,
    Selection,
    complex_mac_matrix,
    modal_phase_collinearity,
)


class GuideSettings(BaseModel):
    """Thresholds of the guided recovery; ranges declared here only."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    freq_tolerance: float = Field(0.15, gt=0, lt=0.5, description="|f - f_FE| / f_FE")
    min_mac: float = Field(0.7, gt=0, le=1.0, description="pole shape vs FE shape")
    found_mac: float = Field(0.8, gt=0, le=1.0, description="a selected mode matches a guide")
    min_order_fraction: float = Field(0.25, gt=0, le=1.0, description="of the model orders")
    max_spread: float = Field(0.02, gt=0, lt=0.2, description="|f - median| / median kept")


@dataclass(frozen=True)
class GuidedSelection:
    """A selection with the guided modes added; ``guided`` (n_modes,) marks them."""

    selection: Selection
    guided: np.ndarray


def _matched_guides(selection: Selection, mac_sel: np.ndarray, guide_f: np.ndarray,
                    settings: GuideSettings) -> np.ndarray:
    """(n_guide,) True where a selected mode has the guide's shape near its frequency."""
    if selection.frequencies_hz.size == 0:
        return np.zeros(guide_f.size, dtype=bool)
    rel = np.abs(selection.frequencies_hz[:, None] / guide_f[None, :] - 1.0)
    return np.any((mac_sel >= settings.found_mac) & (rel <= settings.freq_tolerance), axis=0)


def _candidates(poles: Poles, physical: np.ndarray, mode_index: np.ndarray, k: int,
                mac_pole: np.ndarray, mac_sel: np.ndarray, guide_f: np.ndarray,
                settings: GuideSettings) -> np.ndarray:
    """Indices of the poles that belong to guide mode ``k`` (one per model order, best MAC)."""
    near = np.abs(poles.frequencies_hz / guide_f[k] - 1.0) <= settings.freq_tolerance
    own = np.argmax(mac_pole, axis=1) == k
    n_auto = mac_sel.shape[0]
    automatic = (mode_index >= 0) & (mode_index < n_auto)
    owner = np.where(automatic, mode_index, 0)
    # a pole of a selected mode may move only if that mode is not itself this guide's match;
    # poles of a mode recovered for another guide stay there
    free = mode_index < 0
    if n_auto:
        free |= automatic & (mac_sel[owner, k] < settings.found_mac)
    cand = np.flatnonzero(physical & near & own & free & (mac_pole[:, k] >= settings.min_mac))
    if cand.size == 0:
        return cand
    f_med = np.median(poles.frequencies_hz[cand])
    cand = cand[np.abs(poles.frequencies_hz[cand] / f_med - 1.0) <= settings.max_spread]
    best = {}
    for i in cand[np.argsort(-mac_pole[cand, k])]:
        best.setdefault(int(poles.orders[i]), int(i))
    return np.array(sorted(best.values()), dtype=int)


def _summarise(poles: Poles, mode_index: np.ndarray, physical, stable) -> Selection:
    """Selection statistics from a pole-to-mode assignment, modes in ascending frequency."""
    labels = [k for k in np.unique(mode_index) if k >= 0]
    groups = [np.flatnonzero(mode_index == k) for k in labels]
    groups.sort(key=lambda g: np.median(poles.frequencies_hz[g]))
    new_index = np.full(mode_index.size, -1, dtype=int)
    reps = []
    for k, g in enumerate(groups):
        new_index[g] = k
        f = poles.frequencies_hz[g]
        reps.append(int(g[np.argmin(np.abs(f - np.median(f)))]))
    shapes = poles.shapes[np.array(reps, dtype=int)] if reps else \
        np.zeros((0, poles.shapes.shape[1]), complex)
    return Selection(
        frequencies_hz=np.array([np.median(poles.frequencies_hz[g]) for g in groups], float),
        damping_ratios=np.array([np.median(poles.damping_ratios[g]) for g in groups], float),
        shapes=shapes, mpc=modal_phase_collinearity(shapes),
        n_orders_present=np.array([np.unique(poles.orders[g]).size for g in groups], int),
        physical=physical, stable=stable, mode_index=new_index)


def recover_guided_modes(poles: Poles, selection: Selection, guide_frequencies_hz,
                         guide_shapes, n_orders: int,
                         settings: GuideSettings | None = None) -> GuidedSelection:
    """Add the guide modes the automatic selection missed (see the module docstring).

    Args:
        poles: all SSI poles.
        selection: the automatic selection of the same poles.
        guide_frequencies_hz: (n_guide,) FE frequencies.
        guide_shapes: (n_guide, n_sensors) FE shapes at the sensors (vertical families only).
        n_orders: number of model orders computed.
        settings: thresholds.

    Returns:
        The new selection (ascending frequency) and which of its modes were recovered.
    """
    settings = settings or GuideSettings()
    guide_f = np.asarray(guide_frequencies_hz, float)
    guide_s = np.asarray(guide_shapes)
    mac_pole = complex_mac_matrix(poles.shapes, guide_s)
    mac_sel = complex_mac_matrix(selection.shapes, guide_s)
    mode_index = selection.mode_index.copy()
    n_auto = selection.frequencies_hz.size
    min_orders = max(3, int(np.ceil(settings.min_order_fraction * n_orders)))
    next_label = n_auto
    for k in np.flatnonzero(~_matched_guides(selection, mac_sel, guide_f, settings)):
        cand = _candidates(poles, selection.physical, mode_index, int(k), mac_pole, mac_sel,
                           guide_f, settings)
        if np.unique(poles.orders[cand]).size >= min_orders:
            mode_index[cand] = next_label
            next_label += 1
    if next_label == n_auto:
        return GuidedSelection(selection, np.zeros(n_auto, dtype=bool))
    summary = _summarise(poles, mode_index, selection.physical, selection.stable)
    # a mode is "guided" when most of its poles came from the recovery
    guided = np.array([np.mean(mode_index[summary.mode_index == k] >= n_auto) > 0.5
                       for k in range(summary.frequencies_hz.size)], dtype=bool)
    return GuidedSelection(summary, guided)


#: mode families a vertical accelerometer array cannot see (their small vertical components
#: can still look like a vertical shape by MAC, which ignores amplitude)
NOT_VERTICAL = ("longitudinal", "lateral")


@dataclass(frozen=True)
class FEGuide:
    """FE modes of the vertical families at the sensors, ascending frequency.

    ``frequencies_hz`` (n,), ``shapes`` (n, n_sensors) mass-normalised, ``descriptions`` (n,).
    """

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    descriptions: tuple[str, ...]


def fe_guide(model, sensor_xy, n_modes: int = 30, max_hz: float | None = None) -> FEGuide:
    """The guide of :func:`recover_guided_modes` from a bridge model file's FE model."""
    from fe_update.fe import modal_analysis

    return guide_from_modes(modal_analysis(model, n_modes), sensor_xy, max_hz)


def guide_from_modes(modes, sensor_xy, max_hz: float | None = None) -> FEGuide:
    """The guide of FE modes already computed (:class:`~fe_update.fe.modal.BridgeModes`):
    the vertical families up to ``max_hz``, their shapes at ``sensor_xy`` (n_sensors, 2)."""
    keep = [i for i, d in enumerate(modes.descriptions) if not d.startswith(NOT_VERTICAL)
            and (max_hz is None or modes.frequencies_hz[i] <= max_hz)]
    shapes = modes.vertical_at(np.asarray(sensor_xy, float).reshape(-1, 2))
    return FEGuide(modes.frequencies_hz[keep].copy(), shapes[keep],
                   tuple(modes.descriptions[i] for i in keep))


def guide_report(result, guide: FEGuide, settings: GuideSettings | None = None) -> list[dict]:
    """For each guide mode: the identified mode that matches it, or why none does.

    ``result`` is an :class:`~fe_update.oma.identify.OMAResult`. Rows: ``guide`` index,
    ``description``, ``fe_hz``, ``measured`` index (-1 if none), ``mac`` and ``reason`` (empty
    when matched): either the sensors cannot tell the mode from another guide mode (MAC of
    the two FE shapes >= ``found_mac``), or the stabilisation diagram holds too few poles of
    that shape (counted the way :func:`recover_guided_modes` counts them).
    """
    settings = settings or GuideSettings()
    s = result.stabilisation
    mac_sel = complex_mac_matrix(result.shapes, guide.shapes)
    mac_guide = complex_mac_matrix(guide.shapes, guide.shapes)
    mac_pole = complex_mac_matrix(s.shapes, guide.shapes)
    n_orders = int(np.unique(s.orders).size) - 1
    rows = []
    for k, f in enumerate(guide.frequencies_hz):
        near = np.abs(result.frequencies_hz / f - 1.0) <= settings.freq_tolerance
        score = np.where(near, mac_sel[:, k], 0.0) if mac_sel.size else np.zeros(0)
        j = int(np.argmax(score)) if score.size and score.max() >= settings.found_mac else -1
        reason = ""
        if j < 0:
            twin = [i for i in np.flatnonzero(mac_guide[k] >= settings.found_mac) if i != k
                    and abs(guide.frequencies_hz[i] / f - 1.0) <= settings.freq_tolerance]
            poles = s.physical & (np.abs(s.frequencies_hz / f - 1.0) <= settings.freq_tolerance)
            poles &= mac_pole[:, k] >= settings.min_mac
            n_found = int(np.unique(s.orders[poles]).size)
            need = max(3, int(np.ceil(settings.min_order_fraction * n_orders)))
            reason = (f"the sensors cannot tell it from {guide.descriptions[twin[0]]} (MAC "
                      f"{mac_guide[k, twin[0]]:.2f} of the FE shapes)" if twin else
                      f"its shape appears at {n_found} model order(s) of the stabilisation "
                      f"diagram, fewer than the {need} needed: too weakly excited in this "
                      "record, or a node line under the sensors")
        rows.append({"guide": k, "description": guide.descriptions[k], "fe_hz": float(f),
                     "measured": j, "mac": float(mac_sel[j, k]) if j >= 0 else float("nan"),
                     "reason": reason})
    return rows
