"""``fe-update identify WORKBOOK.xlsx --model CALIBRATED.toml --out DIR``.

Identifies the parameters of the truck of one workbook run from the bridge accelerations with a
bootstrap particle filter over the calibrated FE bridge's modes. Uses the run's speed, lane,
direction and entry time, the ``vehicles`` row (static axle loads -> axle masses with
g = 9.81 m/s2, axle spacing, track width) and the ``profile`` sheet (the deck profile under the
wheels) where present. Writes plots, ``report.xlsx``, ``report.html`` and
``identification.json`` into DIR (atomically), and optionally the JSON to ``--json``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from fe_update.errors import InputError
from fe_update.identify.identification import IdentifyOptions, identify_passage
from fe_update.identify.report import write_report
from fe_update.identify.vehicle_params import nominal_vehicle

#: chainage grid of the road under the wheels (m): spacing and run-out beyond the deck ends
ROAD_DX_M = 0.05
ROAD_RUNOUT_M = 60.0


def register(subparsers) -> None:
    p = subparsers.add_parser("identify", help="identify the test truck's parameters from a "
                              "run's bridge accelerations (particle filter)")
    p.add_argument("workbook", metavar="WORKBOOK.xlsx", help="field-test workbook with runs")
    p.add_argument("--model", required=True, metavar="CALIBRATED.toml",
                   help="bridge model file (the calibrated one)")
    p.add_argument("--run", default=None, help="run_id (default: the first run)")
    p.add_argument("--vehicle-model", type=int, default=1, help="1, 2 or 3 (default 1)")
    p.add_argument("--particles", type=int, default=2000, help="number of particles")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--modes", type=int, default=20, help="FE modes in the VBI (default 20)")
    p.add_argument("--noise-ratio", type=float, default=0.05,
                   help="noise std as a fraction of the record RMS (default 0.05)")
    p.add_argument("--prior-width", type=float, default=0.5,
                   help="relative prior width around nominal values (default 0.5)")
    p.add_argument("--substeps", type=int, default=None,
                   help="Newmark steps per sample (default: from the highest mode)")
    p.add_argument("--profile-interpolation", choices=("cubic", "linear"), default="cubic",
                   help="road between the profile sheet's survey points (default cubic)")
    p.add_argument("--json", default=None, metavar="OUT.json", help="also write the JSON here")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.set_defaults(func=run)


def identify_options(vehicle_model: int = 1, particles: int = 1000, noise_ratio: float = 0.05,
                     prior_width: float = 0.5, substeps: int | None = None) -> IdentifyOptions:
    """Validated :class:`IdentifyOptions`; a bad value is a one-line InputError naming its flag."""
    try:
        return IdentifyOptions(vehicle_model=vehicle_model, n_particles=particles,
                               noise_ratio=noise_ratio, prior_width=prior_width,
                               substeps=substeps)
    except ValueError as exc:
        err = exc.errors()[0] if hasattr(exc, "errors") else None
        if err is None:
            raise InputError(f"identify options: {exc}") from None
        flag = {"vehicle_model": "--vehicle-model", "n_particles": "--particles",
                "noise_ratio": "--noise-ratio", "prior_width": "--prior-width",
                "substeps": "--substeps"}.get(str(err["loc"][0]), str(err["loc"][0]))
        raise InputError(f"{flag} = {err.get('input')!r}: {err['msg']}") from None


def _options(args) -> IdentifyOptions:
    return identify_options(args.vehicle_model, args.particles, args.noise_ratio,
                            args.prior_width, args.substeps)


def _select_run(wb, run_id):
    if not wb.runs:
        raise InputError(f"{wb.path}: sheet 'runs' has no run; expected at least one truck "
                         f"passage to identify from")
    if run_id is None:
        return wb.runs[0]
    for r in wb.runs:
        if r.run_id == run_id:
            return r
    raise InputError(f"--run {run_id!r}: not in sheet 'runs' of {wb.path}; expected one of "
                     f"{[r.run_id for r in wb.runs]}")


def _road(wb, length_m, interpolation: str = "cubic"):
    """Road under the wheels: the ``profile`` sheet resampled on a ROAD_DX_M grid by a cubic
    spline (end values held beyond the survey), or a smooth road without one.

    A cubic spline rather than linear interpolation: a survey every 0.1 m resolves wavelengths
    down to ~0.5 m only a few points per wavelength, and the chords of linear interpolation
    distort the profile's slope (the wheels' vertical velocity), a model error that biased the
    identified stiffnesses by several percent on the example workbook. ``interpolation`` =
    ``linear`` gives the chords (a survey of a road known to be piecewise linear)."""
    from scipy.interpolate import CubicSpline

    from fe_update.vbi.profile import build_road, smooth_road

    if wb.profile is None:
        return smooth_road(-ROAD_RUNOUT_M, length_m + ROAD_RUNOUT_M)
    x = np.arange(-ROAD_RUNOUT_M, length_m + ROAD_RUNOUT_M + ROAD_DX_M / 2, ROAD_DX_M)
    p = wb.profile
    ch, order = np.unique(np.asarray(p.chainage_m, float), return_index=True)
    if ch.size < 4:
        raise InputError(f"{wb.path}: sheet 'profile' has {ch.size} distinct chainages; "
                         f"expected at least 4 survey points")

    def track(values_mm):
        v = np.asarray(values_mm, float)[order] * 1e-3
        if interpolation == "linear":
            return np.interp(x, ch, v)
        return CubicSpline(ch, v)(np.clip(x, ch[0], ch[-1]))

    centre = track(p.elevation_mm)
    left = track(p.left_mm) if p.left_mm is not None else centre
    right = track(p.right_mm) if p.right_mm is not None else centre
    return build_road(x, None, left[None], right[None], 1)


def identify_workbook_run(wb, bridge, run_id: str | None, options: IdentifyOptions,
                          seed: int = 0, profile_interpolation: str = "cubic"):
    """Identify the truck of one run of workbook ``wb`` over the modal ``bridge``.

    Uses the run's speed, lane, direction and entry time, its ``vehicles`` row and the
    ``profile`` sheet where present (``profile_interpolation``: see :func:`_road`). Returns an
    :class:`~fe_update.identify.result.IdentificationResult`.
    """
    run_ = _select_run(wb, run_id)
    if run_.vehicle_id not in wb.vehicles:
        raise InputError(f"{wb.path}: sheet 'runs', run {run_.run_id!r}: vehicle_id "
                         f"{run_.vehicle_id!r} is not in sheet 'vehicles'")
    veh = wb.vehicles[run_.vehicle_id]
    nominal = nominal_vehicle(options.vehicle_model, veh.axle_spacing_m, veh.track_width_m,
                              veh.front_axle_load_kN, veh.rear_axle_load_kN)
    xy = {s.sensor_id: (s.x_m, s.y_m) for s in wb.sensors}
    rec = run_.record
    sensors_xy = np.array([xy[s] for s in rec.sensor_ids], float)
    return identify_passage(bridge, nominal, rec.time_s, rec.data, sensors_xy, run_.speed_kmh,
                            run_.lane_y_m, run_.direction, run_.entry_time_s, options,
                            np.random.default_rng(seed),
                            road=_road(wb, bridge.length_m, profile_interpolation),
                            run_id=run_.run_id, sensor_ids=rec.sensor_ids, seed=seed)


def run(args: argparse.Namespace) -> int:
    from fe_update.model import load_model
    from fe_update.vbi.bridge import fe_bridge
    from fe_update.workbook import read_workbook

    from fe_update.outputs import check_output_folder

    options = _options(args)
    if not 1 <= args.modes <= 200:
        raise InputError(f"--modes = {args.modes}: expected 1..200")
    inputs = (args.workbook, args.model)
    check_output_folder(args.out, inputs)
    wb = read_workbook(args.workbook)
    _select_run(wb, args.run)  # a bad --run fails before the FE work
    model = load_model(args.model)
    bridge = fe_bridge(model, args.modes)
    res = identify_workbook_run(wb, bridge, args.run, options, seed=args.seed,
                                profile_interpolation=args.profile_interpolation)
    out = write_report(res, Path(args.out), json_path=Path(args.json) if args.json else None,
                       inputs=inputs)
    print(f"identified {len(res.names)} parameters of the truck of run {res.run_id} "
          f"({options.n_particles} particles); report in {out}")
    for i, n in enumerate(res.names):
        print(f"  {n} ({res.aliases[i]}): {res.mean[i]:.5g} +- {res.std[i]:.3g} "
              f"[{res.ci95[0, i]:.5g}, {res.ci95[1, i]:.5g}]")
    return 0
