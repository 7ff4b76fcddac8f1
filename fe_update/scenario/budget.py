"""Work of a VBI passage batch, known before the road or the passage is built
(:mod:`fe_update.budget`).

Steps: the Newmark time levels of :func:`fe_update.vbi.passage.passage_time_grid`,
n_steps = ceil(run_up / (v dt)) + ceil(((L + vehicle length) / v + free vibration) / dt) + 1,
times the batch members (roughness samples).

Memory, bytes (an upper bound fitted to measured peaks, see below):

* 8·n_batch·n_steps·(2 + 5·n_stations + 5·n_wheels): the recorded histories (displacement,
  velocity, acceleration per station, contact force per wheel), the road under the wheels and
  its rate, and the temporaries of the output statistics;
* 8·n_steps·n_wheels·n_modes·4: the deck ordinates under the wheels;
* 8·n_batch·n_x·6: the road elevations of both tracks (n_x grid points) and their copies;
* 32·min(64, n_batch)·n_fft: one chunk of the ISO 8608 spectral synthesis (an FFT of
  n_fft = max(n_x, 4 / (n_min dx)) points);
* 8·n_batch·n_steps·3·n_vehicle_dof when the vehicle's own response is recorded;
* 64 MiB for the libraries a run loads (pandas, scipy.fft, ...).

Measured (VmHWM rise of ``prepare``, ``simulate`` and the response tables): 33 MB … 948 MB
for beam and FE bridges, sprung mass and Models 1-3, 1 to 2000 samples, 1 to 9 stations,
dx 0.02 and 0.002 m; the estimate is 1.3–2.7 times each above 50 MB, about 2 times for single
passages (``tests/hostile/test_budget.py``).
"""

from __future__ import annotations

import math

from fe_update.budget import FLOAT, Estimate
from fe_update.scenario.specs import RoadSpec

#: spectral synthesis chunk of :func:`fe_update.vbi.profile.iso8608_profiles`
ROUGHNESS_CHUNK = 64
#: libraries loaded during a run
BASE_BYTES = 64 * 2**20


def passage_steps(length_m: float, vehicle_length_m: float, speed_m_s: float, dt_s: float,
                  run_up_m: float = 0.0, free_vibration_s: float = 0.0) -> float:
    """Time levels of one passage (as :func:`fe_update.vbi.passage.passage_time_grid`)."""
    pre = math.ceil(run_up_m / (speed_m_s * dt_s) - 1e-9)
    post = math.ceil(((length_m + vehicle_length_m) / speed_m_s + free_vibration_s) / dt_s
                     - 1e-9)
    return float(pre + post + 1)


def road_points(road: RoadSpec, length_m: float, vehicle_length_m: float) -> float:
    """Points of the road grid (as :func:`fe_update.scenario.build.road_grid`)."""
    margin = road.run_up_m() + vehicle_length_m + 1.0
    return (length_m + 2 * margin) / road.dx_m + 2


def fft_points(road: RoadSpec, n_x: float) -> float:
    """Length of the ISO 8608 synthesis FFT (0 for a road without roughness)."""
    if not road.rough:
        return 0.0
    return 1.1 * max(n_x, 4.0 / (road.band_cycles_m[0] * road.dx_m))


def passage_estimate(what: str, *, n_batch: int, n_steps: float, n_wheels: int, n_modes: int,
                     n_stations: int, road: RoadSpec, length_m: float,
                     vehicle_length_m: float, vehicle_dofs: int = 0,
                     base_bytes: float = BASE_BYTES) -> Estimate:
    """Memory and steps of ``n_batch`` passages of ``n_steps`` time levels (see module)."""
    n_x = road_points(road, length_m, vehicle_length_m)
    n_road = n_batch if road.rough else 1
    histories = n_batch * n_steps * (2 + 5 * n_stations + 5 * n_wheels + 3 * vehicle_dofs)
    memory = FLOAT * (histories + 4.0 * n_steps * n_wheels * n_modes + 6.0 * n_road * n_x)
    memory += 4 * FLOAT * min(ROUGHNESS_CHUNK, n_road) * fft_points(road, n_x) + base_bytes
    return Estimate(
        what=(f"{what} ({n_batch:,} passage(s) x {n_steps:,.0f} time steps, road grid "
              f"{n_x:,.0f} points)"),
        memory_bytes=memory, steps=float(n_batch) * n_steps,
        hint="use fewer samples, a larger solver.dt_s or road.dx_m, a higher speed or a "
             "shorter free_vibration_s/approach_m")
