"""``fe-update simulate SCENARIO.toml --out DIR [--seed S] [--samples N]``.

Writes ``DIR/response.csv`` (spec columns; for a batch the sample mean), for a batch also
``DIR/response_std.csv`` (same columns, sample standard deviation), and PNG plots. Output goes
to a temporary folder first and is renamed into place, so a failed run writes nothing.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from fe_update.cli import about
from fe_update.cli import seed as cli_seed
from fe_update.errors import InputError
from fe_update.finite import require_finite
from fe_update.outputs import RunOutputs
from fe_update.scenario import prepare

#: why a passage's response stops being finite, and what to change
DIVERGED = ("the time integration overflowed; check the bridge and vehicle values for a "
            "near-zero mass or an extreme stiffness, and solver.dt_s")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate", help="vehicle-bridge interaction passage(s) from a scenario TOML"
    )
    p.add_argument("scenario", help="scenario TOML (see docs/vbi-scenario-keys.md)")
    p.add_argument("--out", required=True, help="output folder (made if missing; an "
                   "earlier output of this command there is replaced, any other folder refused)")
    p.add_argument("--seed", type=cli_seed, default=None,
                   help="roughness seed (overrides road.seed)")
    p.add_argument(
        "--samples",
        type=int,
        default=None,
        help="number of roughness samples (overrides road.samples)",
    )
    p.set_defaults(func=run)


def response_table(res, labels, stat: str = "mean") -> pd.DataFrame:
    """Spec columns for t >= 0: time_s, disp/vel/acc per station, contact per wheel."""
    keep = res.time_s >= -1e-12
    reduce = (lambda a: a.mean(0)) if stat == "mean" else (lambda a: a.std(0))
    cols = {"time_s": np.round(res.time_s[keep], 12)}
    for j, lab in enumerate(labels):
        cols[f"disp_m_x{lab}"] = reduce(res.disp_m[:, keep, j])
        cols[f"vel_m_s_x{lab}"] = reduce(res.vel_m_s[:, keep, j])
        cols[f"acc_m_s2_x{lab}"] = reduce(res.acc_m_s2[:, keep, j])
    for w, name in enumerate(res.wheel_names):
        cols[f"contact_N_{name}"] = reduce(res.contact_N[:, keep, w])
    return pd.DataFrame(cols)


def run(args) -> int:
    if args.samples is not None and args.samples < 1:
        raise InputError(f"--samples = {args.samples}: expected an integer >= 1")
    outputs = RunOutputs([args.scenario])
    outputs.folder(args.out)  # checked and locked before any work
    with about(args.scenario):
        setup = prepare(args.scenario, seed=args.seed, samples=args.samples)
        res = setup.stepper.simulate(record_vehicle=False)
    require_finite(f"{args.scenario}: the passage", DIVERGED, displacement_m=res.disp_m,
                   velocity_m_s=res.vel_m_s, acceleration_m_s2=res.acc_m_s2,
                   contact_force_N=res.contact_N)
    out = Path(args.out)
    with outputs.staged() as staged:
        tmp = staged["--out"]
        response_table(res, setup.station_labels).to_csv(tmp / "response.csv", index=False)
        if res.disp_m.shape[0] > 1:
            response_table(res, setup.station_labels, "std").to_csv(
                tmp / "response_std.csv", index=False
            )
        if setup.scenario.output.plots:
            from fe_update.report.vbi import plot_response

            plot_response(res, setup.station_labels, tmp, setup.stepper.road)
    keep = res.time_s >= 0
    for j, lab in enumerate(setup.station_labels):
        peak = res.disp_m[:, keep, j].max(axis=1)
        if peak.size > 1:  # the mean of the peaks, not the peak of the mean history
            print(f"x = {lab} m: peak deflection, mean over {peak.size} samples "
                  f"{peak.mean() * 1e3:.4f} mm (std {peak.std() * 1e3:.4f} mm)")
        else:
            print(f"x = {lab} m: peak deflection {peak.mean() * 1e3:.4f} mm")
    lost = res.loss_of_contact.any(axis=0)
    for w, name in enumerate(res.wheel_names):
        if lost[w]:
            n = int(res.loss_of_contact[:, w].sum())
            print(
                f"warning: wheel {name} lost contact (force <= 0) in {n} of "
                f"{res.loss_of_contact.shape[0]} sample(s)",
                file=sys.stderr,
            )
    print(f"wrote {out / 'response.csv'} ({int(keep.sum())} steps, dt = {res.dt_s:.3g} s)")
    return 0
