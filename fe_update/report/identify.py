"""Identification report: PNG plots, ``report.xlsx``, a self-contained ``report.html`` and
``identification.json``, written into the folder it is given (the command stages it)."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from fe_update.identify.result import IdentificationResult
from fe_update.report import kit, numbers
from fe_update.report.kit import Block
from fe_update.report.sentences import (
    identification_summary,
    value_with_unit,
    vehicle_parameter_name,
)

#: label of the time axis of every plot
_TIME = "time since entry (s)"


def parameter_table(res: IdentificationResult, truth: dict | None = None) -> pd.DataFrame:
    """One row per identified parameter (and the fixed ones, marked 'fixed at nominal')."""
    rows = []
    for i, n in enumerate(res.names):
        row = {"parameter": n, "alias": res.aliases[i], "status": "identified",
               "mean": res.mean[i], "std": res.std[i], "ci95_low": res.ci95[0, i],
               "ci95_high": res.ci95[1, i], "cov_pct": 100 * res.std[i] / abs(res.mean[i]),
               "prior_lower": res.prior_lower[i], "prior_upper": res.prior_upper[i]}
        if truth is not None and n in truth:
            row["truth"] = truth[n]
            row["error_pct"] = 100 * (res.mean[i] / truth[n] - 1)
        rows.append(row)
    for n, v in res.fixed.items():
        rows.append({"parameter": n, "alias": "", "status": "fixed at nominal", "mean": v})
    df = pd.DataFrame(rows)
    df["unit"] = [(numbers.quantity_of(n) or numbers.RATIO).unit for n in df["parameter"]]
    return df


#: columns of the parameter table in the row's own quantity
_PER_ROW = ("mean", "std", "ci95_low", "ci95_high", "prior_lower", "prior_upper", "truth")


def parameter_block(res: IdentificationResult, truth: dict | None = None) -> Block:
    """The parameter table with each row's quantity (masses, stiffnesses, dampers)."""
    df = parameter_table(res, truth)
    per_row = [numbers.quantity_of(n) or numbers.RATIO for n in df["parameter"]]
    return Block(df, quantities={c: per_row for c in _PER_ROW if c in df})


def _parameters_html(res: IdentificationResult, truth: dict | None) -> str:
    df = parameter_table(res, truth)
    per_row = [numbers.quantity_of(n) or numbers.RATIO for n in df["parameter"]]
    cols = [c for c in ("alias", "status", *_PER_ROW[:4], "cov_pct", *_PER_ROW[4:],
                        "error_pct") if c in df]
    shown = pd.DataFrame({"parameter": [vehicle_parameter_name(n) for n in df["parameter"]],
                          "unit": [q.page_unit for q in per_row], **{c: df[c] for c in cols}})
    labels = {"ci95_low": "95 % low", "ci95_high": "95 % high", "cov_pct": "std / mean",
              "prior_lower": "prior low", "prior_upper": "prior high", "error_pct": "error"}
    return kit.html_table(Block(shown, labels=labels, quantities={
        "parameter": None, "unit": None, "alias": None, "status": None,
        **{c: per_row for c in _PER_ROW if c in df}}))


def _plot_progressive(res: IdentificationResult) -> plt.Figure:
    p = len(res.names)
    ncol = 2 if p > 1 else 1
    nrow = int(np.ceil(p / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(6 * ncol, 2.6 * nrow), squeeze=False)
    for i, ax in enumerate(axes.flat):
        if i >= p:
            ax.axis("off")
            continue
        q = numbers.quantity_of(res.names[i]) or numbers.RATIO
        m, s = q.scale * res.history_mean[:, i], q.scale * res.history_std[:, i]
        ax.fill_between(res.time_s, m - 2 * s, m + 2 * s, color="C0", alpha=0.25,
                        label="mean ± 2 std")
        ax.plot(res.time_s, m, color="C0", label="posterior mean (filter)")
        title = numbers.header(f"{vehicle_parameter_name(res.names[i])} {res.aliases[i]}", q)
        kit.finish_axes(ax, _TIME, title=title, title_size=9)
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def _plot_ess(res: IdentificationResult) -> plt.Figure:
    fig, ax = plt.subplots(figsize=(7, 2.8))
    ax.plot(res.time_s, res.ess, lw=1)
    r = res.resampled
    ax.plot(res.time_s[r], res.ess[r], "r.", ms=3, label="resampled after this step")
    kit.finish_axes(ax, _TIME, "ESS", f"effective sample size (N = {res.n_particles})",
                    legend=7)
    fig.tight_layout()
    return fig


def _plot_forces(res: IdentificationResult) -> plt.Figure:
    fig, ax = plt.subplots(figsize=(7, 3.2))
    for j, lab in enumerate(res.wheel_labels):
        ax.plot(res.time_s, res.contact_force_N[:, j] / 1e3, color=f"C{j}", label=lab)
        ax.axhline(res.static_wheel_load_N[j] / 1e3, color=f"C{j}", ls="--", lw=0.8)
    kit.finish_axes(ax, _TIME, "interaction force (kN)",
                    "re-simulated axle forces (posterior mean); dashed: static loads", legend=7)
    fig.tight_layout()
    return fig


def _plot_acc(res: IdentificationResult) -> plt.Figure:
    s = len(res.sensor_ids)
    fig, axes = plt.subplots(s, 1, figsize=(7, 2.4 * s), squeeze=False)
    for j, ax in enumerate(axes[:, 0]):
        ax.plot(res.time_s, res.measured_acc_m_s2[:, j], color="0.6", lw=0.8, label="measured")
        ax.plot(res.time_s, res.predicted_acc_m_s2[:, j], color="C3", lw=1,
                label="predicted (posterior mean)")
        kit.finish_axes(ax, ylabel="acc (m/s2)", title=f"sensor {res.sensor_ids[j]}",
                        title_size=9)
    axes[-1, 0].set_xlabel(_TIME)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    return fig


PLOTS = {"progressive_estimates.png": _plot_progressive, "ess.png": _plot_ess,
         "axle_forces.png": _plot_forces, "acceleration_fit.png": _plot_acc}


def _history_tables(res: IdentificationResult) -> dict[str, pd.DataFrame]:
    """The time series sheets: progressive estimates, axle forces, accelerations."""
    hist = {"time_s": res.time_s}
    for i, n in enumerate(res.names):
        hist[f"{n}_mean"] = res.history_mean[:, i]
        hist[f"{n}_std"] = res.history_std[:, i]
    hist["ess"] = res.ess
    hist["resampled"] = res.resampled
    forces = {"time_s": res.time_s}
    for j, lab in enumerate(res.wheel_labels):
        forces[f"contact_N_{lab}"] = res.contact_force_N[:, j]
        forces[f"static_N_{lab}"] = np.full(res.time_s.size, res.static_wheel_load_N[j])
    acc = {"time_s": res.time_s}
    for j, sid in enumerate(res.sensor_ids):
        acc[f"measured_{sid}"] = res.measured_acc_m_s2[:, j]
        acc[f"predicted_{sid}"] = res.predicted_acc_m_s2[:, j]
    return {"progressive": pd.DataFrame(hist), "axle_forces": pd.DataFrame(forces),
            "acceleration": pd.DataFrame(acc)}


def _info_table(res: IdentificationResult) -> pd.DataFrame:
    return pd.DataFrame({"key": ["run", "vehicle_model", "particles", "seed", "log_likelihood"]
                         + [f"noise_std_m_s2_{s}" for s in res.sensor_ids],
                         "value": [res.run_id, res.vehicle_model, res.n_particles, res.seed,
                                   res.log_likelihood] + list(res.noise_std_m_s2)})


def write_xlsx(res: IdentificationResult, path: Path, truth: dict | None = None) -> Path:
    """``report.xlsx``: parameters, progressive, axle_forces, acceleration, info."""
    return kit.write_xlsx(path, {"parameters": parameter_block(res, truth),
                                 **_history_tables(res), "info": _info_table(res)})


_TITLES = {"ess.png": "Effective sample size"}
_CAPTIONS = {
    "progressive_estimates.png": "Posterior mean ± 2 std of each parameter as the truck "
                                 "crosses (the filter's estimate after each record step).",
    "ess.png": "Effective sample size of the particle filter; red: resampled after the step.",
    "axle_forces.png": "Wheel-bridge interaction forces re-simulated with the posterior mean; "
                       "dashed: static loads.",
    "acceleration_fit.png": "Measured accelerations and the posterior-mean prediction per "
                            "sensor.",
}


def render_html(res: IdentificationResult, pngs: dict[str, bytes],
                truth: dict | None = None) -> str:
    """The report as one HTML string (``pngs``: plot file name -> PNG bytes)."""
    fixed = ", ".join(f"{vehicle_parameter_name(k)} = {value_with_unit(v, numbers.quantity_of(k))}"
                      for k, v in res.fixed.items()) or "none"
    method = kit.paragraph(f"Bootstrap particle filter, {res.n_particles} particles, seed "
                           f"{res.seed}, then a least-squares refinement and importance "
                           f"sampling. Held at nominal values: {fixed}.")
    figures = [kit.Section(_TITLES.get(name, name[:-4].replace("_", " ").capitalize()),
                           [kit.figure_html(name, png, _CAPTIONS.get(name))])
               for name, png in pngs.items()]
    body = [kit.Section("Parameters", [_parameters_html(res, truth), method]), *figures,
            kit.Section("Run details", [kit.html_table(_info_table(res))])]
    return kit.page(f"identification {res.run_id}", body,
                    heading=f"Vehicle identification, run {res.run_id}, "
                            f"Model-{res.vehicle_model}",
                    summary=identification_summary(res, truth), toc=True)


def write_report(res: IdentificationResult, folder: Path, truth: dict | None = None) -> Path:
    """Fill ``folder`` (made if missing) with the plots, ``report.xlsx``, ``report.html`` and
    ``identification.json``; returns ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    pngs = {name: kit.figure_png(plot(res)) for name, plot in PLOTS.items()}
    kit.write_pngs(pngs, folder, suffix="")
    write_xlsx(res, folder / "report.xlsx", truth)
    kit.write_text(folder / "report.html", render_html(res, pngs, truth))
    kit.write_text(folder / "identification.json", json.dumps(res.to_json(), indent=2))
    return folder
