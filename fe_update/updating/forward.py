"""FE forward model for the updating: parameter vectors -> FE frequencies and sensor shapes.

Design points are independent FE modal analyses, so they run in parallel processes (joblib,
loky backend) or on a Dask cluster (:func:`fe_update.parallel.map_units`); a
:class:`fe_update.progress.Progress` hears each completed run.
"""

from __future__ import annotations

import numpy as np
from pydantic import ValidationError

from fe_update.errors import InputError, ModelError
from fe_update.fe import modal_analysis
from fe_update.model import BridgeModel, with_values
from fe_update.parallel import map_units
from fe_update.progress import NO_PROGRESS
from fe_update.validation import plain_message


def physical_minimum(model: BridgeModel, key: str) -> float:
    """The schema's lower limit of a numeric key (``gt``/``ge`` constraint), -inf if none."""
    section, field = key.split(".")
    info = type(getattr(model, section)).model_fields[field]
    limits = [getattr(m, "gt", None) for m in info.metadata] + \
        [getattr(m, "ge", None) for m in info.metadata]
    limits = [float(v) for v in limits if v is not None]
    return max(limits) if limits else -np.inf


def model_at(model: BridgeModel, keys: tuple[str, ...], values: np.ndarray) -> BridgeModel:
    """``model`` with the update parameters set to ``values`` (n_params,), re-validated."""
    try:
        return with_values(model, dict(zip(keys, map(float, values))))
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in err["loc"])
        raise InputError(f"update parameter {loc!r}: value {err.get('input')!r} is outside the "
                         f"model's physical range ({plain_message(err['msg'])})") from None


#: mode families a vertical accelerometer cannot measure: their small vertical components can
#: still look like a vertical mode by MAC (MAC ignores amplitude), so they are left out
_NOT_VERTICAL = ("longitudinal", "lateral")


def _design_point(shared, values):
    """One design point (the unit of :func:`fe_update.parallel.map_units`)."""
    model, keys, sensor_xy, n_modes = shared
    return _modal_point(model, keys, values, sensor_xy, n_modes)


def _modal_point(model: BridgeModel, keys, values, sensor_xy, n_modes):
    """The lowest ``n_modes`` vertical (bending/torsion) modes at one parameter point."""
    modes, index = vertical_modes(model_at(model, keys, values), n_modes)
    return modes.frequencies_hz[index], modes.vertical_at(sensor_xy)[index]


def vertical_modes(bridge_model: BridgeModel, n_modes: int):
    """(modes, index): a modal analysis of ``bridge_model`` and the indices (n_modes,) of its
    lowest ``n_modes`` vertical modes among them, the forward's FE modes 0 .. n_modes - 1."""
    n_compute = n_modes + 4
    for _ in range(3):  # widen the eigen solve if lateral/longitudinal modes crowd it
        modes = modal_analysis(bridge_model, n_modes=n_compute)
        keep = np.array([not d.startswith(_NOT_VERTICAL) for d in modes.descriptions])
        index = np.flatnonzero(keep)[:n_modes]
        if len(index) == n_modes:
            return modes, index
        n_compute *= 2
    raise ModelError(f"the FE model has only {len(index)} vertical modes among its lowest "
                     f"{modes.n_modes}; {n_modes} are needed for the pairing")


class FEForward:
    """Callable forward: params (n_points, n_params) natural units -> (freqs (n_points, n_modes)
    Hz, vertical shapes at the sensors (n_points, n_modes, n_sensors) m/sqrt(kg)) of the lowest
    ``n_modes`` vertical modes (vertical bending and torsion; lateral and longitudinal modes
    are skipped).

    ``n_jobs`` as joblib (-1: all cores); ``scheduler`` a Dask scheduler address (the points
    run on that cluster); ``progress`` (:class:`fe_update.progress.Progress`) hears a stage
    "FE runs" per batch of two or more points and each completed run.
    """

    def __init__(self, model: BridgeModel, keys: tuple[str, ...], sensor_xy: np.ndarray,
                 n_modes: int, n_jobs: int = 1, progress=NO_PROGRESS,
                 scheduler: str | None = None):
        self.model = model
        self.keys = tuple(keys)
        self.sensor_xy = np.asarray(sensor_xy, float)
        self.n_modes = n_modes
        self.n_jobs = n_jobs
        self.scheduler = scheduler
        self.progress = progress or NO_PROGRESS

    def __call__(self, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        params = np.atleast_2d(np.asarray(params, float))
        for row in params:  # refuse out-of-range points before starting any worker
            model_at(self.model, self.keys, row)
        single = len(params) == 1
        progress = NO_PROGRESS if single else self.progress
        progress.stage("FE runs", total=len(params))
        out = map_units(_design_point, list(params),
                        shared=(self.model, self.keys, self.sensor_xy, self.n_modes),
                        jobs=1 if single else self.n_jobs,
                        scheduler=None if single else self.scheduler, progress=progress)
        freqs = np.array([f for f, _ in out])
        shapes = np.array([s for _, s in out])
        return freqs, shapes
