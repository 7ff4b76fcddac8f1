"""What one passage is made of, on the measured side and the driven side, and the checks
every identification method makes of it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fe_update.errors import InputError
from fe_update.vbi.profile import RoadProfile


@dataclass(frozen=True)
class PassageRecord:
    """The measured side of one passage.

    time_s (n_samples,) s; acc (n_samples, n_sensors) m/s2, positive up (workbook records);
    sensors_xy (n_sensors, 2) m deck coordinates; sensor_ids (n_sensors,) labels (default
    S1, S2, ...); run_id : the run's label in the result.
    """

    time_s: np.ndarray
    acc: np.ndarray
    sensors_xy: np.ndarray
    sensor_ids: tuple[str, ...] | None = None
    run_id: str = "run"


@dataclass(frozen=True)
class Passage:
    """How the truck crossed: speed_kmh; lane_y_m lateral position of its centreline (m);
    direction +1 (towards +x) or -1; entry_time_s record time at which the front axle
    enters the deck; road : the road under the wheels (default: a smooth road);
    road_errors : (K, 2, n_x) m draws of the road's error about ``road`` on its grid, which
    the default method carries into the posterior
    (:mod:`fe_update.identify.road_uncertainty`; None: the result is conditional on road)."""

    speed_kmh: float
    lane_y_m: float
    direction: int
    entry_time_s: float
    road: RoadProfile | None = None
    road_errors: np.ndarray | None = None


def nominal_rate_hz(time_s: np.ndarray) -> float:
    """Sampling rate (Hz) of a record from its time stamps (n_samples,) s: the mean rate over
    the record, rounded to 1e-6 Hz.

    The rounding matters: workbook time stamps are rounded (to 1 us), and a rate that is off
    by round-off shifts the VBI time grid by ~1e-13 m so that a wheel that should arrive
    exactly on a bearing line (e.g. the rear axle 4.5 m behind at 40 km/h: 0.405 s, a level of
    the 1 and 1.6 kHz grids) lands just off the deck; on elastic bearings that moves a step
    of the wheel load by one level, which changed chi2 / n by 70 % on the example workbook."""
    return float(np.round((time_s.size - 1) / (time_s[-1] - time_s[0]), 6))


def check_sensors(xy: np.ndarray, length_m: float, sensor_ids) -> None:
    for j, (x, _) in enumerate(xy):
        if not 0.0 < x < length_m:
            sid = sensor_ids[j] if sensor_ids is not None else j
            raise InputError(f"sensor {sid}: x_m = {x:g} is not on the bridge deck (0 < x < "
                             f"{length_m:g} m); check the sheet 'sensors'")
