"""Simulated truck-run records (true bridge + true truck) for tests, studies and example data.

Sign convention of workbook records: accelerations are positive UP (the z axis of the bridge
model; sensor direction 'Z'), while the VBI solver works positive down, so a record is
``RECORD_SIGN * acc_down``.
"""

from __future__ import annotations

import numpy as np

from fe_update.conventions import RECORD_SIGN
from fe_update.errors import InputError
from fe_update.scenario import build_vehicle
from fe_update.vbi.profile import RoadProfile, smooth_road
from fe_update.vbi.solver import simulate
from fe_update.vbi.vehicles import VehicleModel

#: the passage is simulated on a grid this many times finer than the record, then sampled
OVERSAMPLING = 16


def vehicle_from_params(vehicle_params) -> VehicleModel:
    """A single VehicleModel from a dict with ``type`` (model1 | model2 | model3 | sprung_mass |
    moving_force) and that type's keys (validated), or a VehicleModel passed through."""
    if isinstance(vehicle_params, VehicleModel):
        return vehicle_params
    return build_vehicle(vehicle_params)


def simulate_run_record(bridge, vehicle_params, speed_kmh: float, lane_y_m: float,
                        direction: int, sensors_xy, fs_hz: float, noise_ratio: float,
                        rng: np.random.Generator, entry_time_s: float,
                        road: RoadProfile | None = None, free_vibration_s: float = 1.0,
                        duration_s: float | None = None):
    """Record of one passage as an engineer's data logger would give it.

    bridge : ModalBridge; vehicle_params : dict (see :func:`vehicle_from_params`) or a
    one-member VehicleModel; speed_kmh; lane_y_m; direction +1/-1; sensors_xy (n_sensors, 2) m;
    fs_hz sampling rate; noise_ratio : Gaussian noise std as a fraction of each sensor's RMS
    acceleration while the vehicle is on the bridge (0.05 = 5 %); rng : explicit generator;
    entry_time_s : record time at which the front axle enters the bridge (the record starts at
    t = 0 with the bridge at rest); road : RoadProfile (default smooth); free_vibration_s :
    record length after the last axle leaves; duration_s : total record length (default:
    entry + passage + free vibration).

    Returns ``time_s (n_samples,)`` and ``acc (n_samples, n_sensors)`` m/s2, positive up.
    The passage is integrated at ``OVERSAMPLING * fs_hz`` and sampled (linear interpolation
    when entry_time_s is not a multiple of 1/fs).
    """
    if not fs_hz > 0 or not speed_kmh > 0 or entry_time_s < 0 or noise_ratio < 0:
        raise InputError(f"simulate_run_record: fs_hz={fs_hz}, speed_kmh={speed_kmh}, "
                         f"entry_time_s={entry_time_s}, noise_ratio={noise_ratio}; expected "
                         f"fs > 0, speed > 0, entry time >= 0, noise >= 0")
    vehicle = vehicle_from_params(vehicle_params)
    if road is None:
        road = smooth_road(-50.0, bridge.length_m + 50.0)
    v = speed_kmh / 3.6
    resp = simulate(bridge, vehicle, road, v, np.asarray(sensors_xy, float), lane_y_m,
                    direction, dt_s=1.0 / (OVERSAMPLING * fs_hz),
                    free_vibration_s=free_vibration_s, record_vehicle=False)
    passage = RECORD_SIGN * resp.acc_m_s2[0]  # (n_fine, n_sensors)
    t_fine = entry_time_s + resp.time_s
    end = duration_s if duration_s is not None else float(t_fine[-1])
    time_s = np.arange(int(np.floor(end * fs_hz + 1e-9)) + 1) / fs_hz
    clean = np.column_stack([np.interp(time_s, t_fine, passage[:, j], left=0.0, right=0.0)
                             for j in range(passage.shape[1])])
    on = (resp.time_s >= 0) & (resp.time_s <= (bridge.length_m + vehicle.length_m) / v)
    rms = np.sqrt(np.mean(passage[on] ** 2, axis=0))
    noise = noise_ratio * rms[None, :] * rng.standard_normal(clean.shape)
    return time_s, clean + noise
