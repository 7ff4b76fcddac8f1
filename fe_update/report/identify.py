"""Identification report: PNG plots, ``report.xlsx``, a self-contained ``report.html`` and
``identification.json``, written into the folder it is given (the command stages it)."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.ticker import LogLocator, NullFormatter

from fe_update.identify.result import IdentificationResult
from fe_update.report import kit, numbers
from fe_update.report.kit import Block
from fe_update.report.sentences import (
    identification_summary,
    in_words,
    parameter_label,
    symbol,
    value_with_unit,
    vehicle_parameter_name,
)

#: label of the time axis of every plot
_TIME = "time since entry (s)"


def parameter_table(res: IdentificationResult, truth: dict | None = None) -> pd.DataFrame:
    """One row per identified parameter (and the fixed ones, marked 'fixed at nominal')."""
    rows = []
    for i, n in enumerate(res.names):
        row = {"parameter": n, "alias": res.aliases[i],
               "status": res.roles[i] if res.roles else "identified",
               "mean": res.mean[i], "std": res.std[i], "ci95_low": res.ci95[0, i],
               "ci95_high": res.ci95[1, i], "cov_pct": 100 * res.std[i] / abs(res.mean[i]),
               "prior_lower": res.prior_lower[i], "prior_upper": res.prior_upper[i]}
        if res.prior_std is not None:
            row["std_over_prior_std"] = res.std[i] / res.prior_std[i]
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
    df["alias"] = [symbol(n, a) for n, a in zip(df["parameter"], df["alias"])]
    per_row = [numbers.quantity_of(n) or numbers.RATIO for n in df["parameter"]]
    cols = [c for c in ("alias", "status", *_PER_ROW[:4], "cov_pct", *_PER_ROW[4:],
                        "error_pct") if c in df]
    shown = pd.DataFrame({"parameter": [vehicle_parameter_name(n) for n in df["parameter"]],
                          "unit": [q.page_unit for q in per_row], **{c: df[c] for c in cols}})
    prior = (("prior 2.5 %", "prior 97.5 %") if res.method == "smc"
             else ("prior lower bound", "prior upper bound"))
    labels = {"ci95_low": "95 % low", "ci95_high": "95 % high", "cov_pct": "std / mean",
              "prior_lower": prior[0], "prior_upper": prior[1], "error_pct": "error"}
    return kit.html_table(Block(shown, labels=labels, quantities={
        "parameter": None, "unit": None, "alias": None, "status": None,
        **{c: per_row for c in _PER_ROW if c in df}}))


def _plot_progressive(res: IdentificationResult) -> plt.Figure:
    p = len(res.names)
    ncol = 2 if p > 1 else 1
    nrow = int(np.ceil(p / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(6 * ncol, 2.4 * nrow + 0.4),
                             squeeze=False, sharex=True)
    x = _history_x(res)
    for i, ax in enumerate(axes.flat):
        if i >= p:
            ax.axis("off")
            continue
        q = numbers.quantity_of(res.names[i]) or numbers.RATIO
        m, s = q.scale * res.history_mean[:, i], q.scale * res.history_std[:, i]
        ax.fill_between(x, m - 2 * s, m + 2 * s, color="C0", alpha=0.25,
                        label="mean ± 2 std")
        ax.plot(x, m, color="C0", label="posterior mean (filter)" if res.history_x is None
                else "posterior mean (tempered)")
        if res.history_x is not None:
            ax.set_xscale("log")
            ax.xaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))  # 9 per decade: slow
            ax.xaxis.set_minor_formatter(NullFormatter())
        title = numbers.header(parameter_label(res.names[i], res.aliases[i]), q)
        bottom = i + ncol >= p  # the lowest panel of its column carries the shared axis
        kit.finish_axes(ax, res.history_label if bottom else None, title=title,
                        title_size=9)
        if bottom:
            ax.xaxis.set_tick_params(labelbottom=True)
    axes.flat[0].legend(fontsize=7)
    kit.panel_margins(fig, bottom=0.6)
    return fig


def _history_x(res: IdentificationResult) -> np.ndarray:
    """Abscissa of the history plots: time (bootstrap) or tempering exponent (smc)."""
    return res.time_s if res.history_x is None else res.history_x


def _plot_ess(res: IdentificationResult) -> plt.Figure:
    fig, ax = plt.subplots(figsize=(7, 2.8))
    x = _history_x(res)
    ax.plot(x, res.ess, lw=1, marker="o" if res.history_x is not None else None, ms=3)
    r = res.resampled
    ax.plot(x[r], res.ess[r], "r.", ms=3, label="resampled after this step")
    if res.history_x is not None:
        ax.set_xscale("log")
    kit.finish_axes(ax, res.history_label, "ESS",
                    f"effective sample size (N = {res.n_particles})", legend=7)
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
    fig, axes = plt.subplots(s, 1, figsize=(7, 2.1 * s + 0.4), squeeze=False, sharex=True)
    for j, ax in enumerate(axes[:, 0]):
        d = res.diagnostics
        if d is not None:
            ax.fill_between(res.time_s, d.band[0, :, j], d.band[1, :, j], color="C3",
                            alpha=0.2, lw=0, label="95 % posterior predictive band")
        ax.plot(res.time_s, res.measured_acc_m_s2[:, j], color="0.4", lw=0.8, label="measured")
        ax.plot(res.time_s, res.predicted_acc_m_s2[:, j], color="C3", lw=1,
                label="predicted (posterior mean)")
        kit.finish_axes(ax, ylabel="acc (m/s2)", title=f"sensor {res.sensor_ids[j]}",
                        title_size=9)
    axes[-1, 0].set_xlabel(_TIME)
    axes[0, 0].legend(fontsize=7)
    kit.panel_margins(fig, hspace=0.35)
    return fig


def _plot_prior_posterior(res: IdentificationResult) -> plt.Figure:
    """Each parameter's prior 95 % range and posterior 95 % interval, relative to the prior
    range's centre: how much the record taught."""
    p = len(res.names)
    fig, ax = plt.subplots(figsize=(7, 0.35 * p + 1.2))
    ref = 0.5 * (res.prior_lower + res.prior_upper)
    y = np.arange(p)[::-1]
    ax.hlines(y, res.prior_lower / ref, res.prior_upper / ref, color="0.75", lw=7,
              label="prior 95 %")
    ax.hlines(y, res.ci95[0] / ref, res.ci95[1] / ref, color="C0", lw=3,
              label="posterior 95 %")
    ax.plot(res.mean / ref, y, "k|", ms=10, label="posterior mean")
    ax.set_yticks(y, [parameter_label(n, a) for n, a in zip(res.names, res.aliases)],
                  fontsize=7)
    kit.finish_axes(ax, "value / centre of the prior range", title="posterior against prior",
                    legend=7)
    fig.tight_layout()
    return fig


def _plot_residuals(res: IdentificationResult) -> plt.Figure:
    """Per sensor: residual RMS at the posterior mean, the estimated error std and the
    stated logger noise (m/s2)."""
    d = res.diagnostics
    x = np.arange(len(res.sensor_ids))
    fig, ax = plt.subplots(figsize=(7, 3.0))
    ax.bar(x - 0.27, d.residual_rms, 0.27, label="residual RMS")
    ax.bar(x, d.sigma_hat, 0.27, label="estimated error std")
    ax.bar(x + 0.27, d.noise_stated, 0.27, label="stated logger noise")
    ax.set_xticks(x, res.sensor_ids, rotation=60, fontsize=7)
    kit.finish_axes(ax, None, "m/s2", "residual against the estimated error")
    # beside the bars, not over them (their heights differ from run to run)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return fig


PLOTS = {"progressive_estimates.png": _plot_progressive, "ess.png": _plot_ess,
         "axle_forces.png": _plot_forces, "acceleration_fit.png": _plot_acc}
#: plots of the default (smc) method only: they need its fit diagnostics
SMC_PLOTS = {"prior_posterior.png": _plot_prior_posterior, "residuals.png": _plot_residuals}


def _history_tables(res: IdentificationResult) -> dict[str, pd.DataFrame]:
    """The time series sheets: progressive estimates, axle forces, accelerations."""
    hist = {"time_s" if res.history_x is None else "tempering_exponent": _history_x(res)}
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
        if res.diagnostics is not None:
            acc[f"band95_low_{sid}"] = res.diagnostics.band[0, :, j]
            acc[f"band95_high_{sid}"] = res.diagnostics.band[1, :, j]
    out = {"progressive": pd.DataFrame(hist), "axle_forces": pd.DataFrame(forces),
           "acceleration": pd.DataFrame(acc)}
    if res.diagnostics is not None:
        out["fit"] = pd.DataFrame([{"sensor": sid, **v} for sid, v in
                                   res.fit_json()["sensors"].items()])
    return out


def _info_rows(res: IdentificationResult) -> list[tuple[str, str, object, object]]:
    """The run details: (key, words, value, quantity) per row."""
    rows = [("run", "run", res.run_id, None),
            ("vehicle_model", "vehicle model", res.vehicle_model, None),
            ("particles", "particles", res.n_particles, None),
            ("seed", "seed", res.seed, None),
            ("log_likelihood", "log-likelihood", res.log_likelihood, numbers.RATIO)]
    # smc: the error std its error model estimated (the stated logger noise is in 'fit');
    # bootstrap: the noise std the filter was given
    words = "estimated error std" if res.method == "smc" else "noise std"
    rows += [(f"noise_std_m_s2_{s}", f"{words} at {s} (m/s²)", v, numbers.ACCELERATION)
             for s, v in zip(res.sensor_ids, res.noise_std_m_s2)]
    rows.append(("prior_columns", "prior_lower / prior_upper of the parameters",
                 "the prior's 2.5 % and 97.5 % quantiles" if res.method == "smc" else
                 "the prior's bounds", None))
    return rows


def _info_block(res: IdentificationResult, page: bool = False) -> Block:
    """The run details with each number in its quantity's digits; ``page``: the keys in
    words (the xlsx keeps them as keys)."""
    # the page names its prior columns in its headers; the xlsx says what its keys hold
    rows = [r for r in _info_rows(res) if not (page and r[0] == "prior_columns")]
    df = pd.DataFrame({"key": [r[1] if page else r[0] for r in rows],
                       "value": pd.Series([r[2] for r in rows], dtype=object)})
    return Block(df, quantities={"key": None, "value": [r[3] for r in rows]})


def write_xlsx(res: IdentificationResult, path: Path, truth: dict | None = None) -> Path:
    """``report.xlsx``: parameters, progressive, axle_forces, acceleration, info."""
    return kit.write_xlsx(path, {"parameters": parameter_block(res, truth),
                                 **_history_tables(res), "info": _info_block(res)})


_TITLES = {"ess.png": "Effective sample size", "prior_posterior.png": "Posterior against prior",
           "residuals.png": "Residuals against the estimated error"}
_CAPTIONS = {
    "progressive_estimates.png": "Posterior mean ± 2 std of each parameter as the truck "
                                 "crosses (the filter's estimate after each record step).",
    "ess.png": "Effective sample size of the particle filter; red: resampled after the step.",
    "axle_forces.png": "Wheel-bridge interaction forces re-simulated with the posterior mean; "
                       "dashed: static loads.",
    "acceleration_fit.png": "Measured accelerations and the posterior-mean prediction per "
                            "sensor (smc: with the 95 % posterior predictive band).",
    "prior_posterior.png": "Each parameter's prior 95 % range (grey) and posterior 95 % "
                           "interval (blue), relative to the centre of the prior range.",
    "residuals.png": "Per sensor: the residual RMS at the posterior mean, the error std the "
                     "model estimated and the logger noise it was told.",
}
_SMC_CAPTIONS = {
    "progressive_estimates.png": "Posterior mean ± 2 std of each parameter along the "
                                 "tempering: the record's weight grows from 0 to the "
                                 "learning rate (1 where the model fits; below 1 where its "
                                 "frequency bands disagree, see 'What it assumed').",
    "ess.png": "Effective sample size before each resampling of the tempered SMC.",
}


def render_html(res: IdentificationResult, pngs: dict[str, bytes],
                truth: dict | None = None) -> str:
    """The report as one HTML string (``pngs``: plot file name -> PNG bytes)."""
    fixed = ", ".join(f"{vehicle_parameter_name(k)} = {value_with_unit(v, numbers.quantity_of(k))}"
                      for k, v in res.fixed.items()) or "none"
    method = _method_html(res, fixed)
    captions = {**_CAPTIONS, **(_SMC_CAPTIONS if res.method == "smc" else {})}
    figures = [kit.Section(_TITLES.get(name, name[:-4].replace("_", " ").capitalize()),
                           [kit.figure_html(name, png, captions.get(name))])
               for name, png in pngs.items()]
    fit = ([kit.Section("How far to trust it", [kit.paragraph(res.diagnostics.verdict)])]
           if res.diagnostics is not None else [])
    body = [*fit, kit.Section("Parameters", [_parameters_html(res, truth), *method]),
            *figures, kit.Section("Run details", [kit.html_table(_info_block(res, page=True))])]
    return kit.page(f"identification {res.run_id}", body,
                    heading=f"Vehicle identification, run {res.run_id}, "
                            f"Model-{res.vehicle_model}",
                    summary=identification_summary(res, truth), toc=True)


def _method_html(res: IdentificationResult, fixed: str) -> list[str]:
    """What method ran and what it assumed (one paragraph, then the stated choices)."""
    if res.method != "smc":
        return [kit.paragraph(f"Bootstrap particle filter, {res.n_particles} particles, seed "
                              f"{res.seed}, then a least-squares refinement and importance "
                              f"sampling. Held at nominal values: {fixed}.")]
    return [kit.paragraph(f"Tempered SMC over the whole record, {res.n_particles} particles, "
                          f"seed {res.seed}, {res.evaluations} simulated passages. Held: "
                          f"{fixed}. What it assumed:"),
            kit.bullet_list([in_words(c, (*res.names, *res.fixed), res.aliases)
                             for c in res.choices])]


def figure_jobs(res: IdentificationResult) -> dict[str, tuple]:
    """The report's plots as :class:`~fe_update.report.kit.FigureRenderer` jobs (file name
    -> job), so that several reports can draw theirs in one pool."""
    plots = {**PLOTS, **(SMC_PLOTS if res.diagnostics is not None else {})}
    return {name: (plot, (res,), 110, False) for name, plot in plots.items()}


def write_report(res: IdentificationResult, folder: Path, truth: dict | None = None,
                 pngs: dict[str, bytes] | None = None) -> Path:
    """Fill ``folder`` (made if missing) with the plots, ``report.xlsx``, ``report.html`` and
    ``identification.json``; returns ``folder``. ``pngs``: the plots already drawn from
    :func:`figure_jobs` (default: drawn here, in parallel where cores are free)."""
    folder = write_tables(res, folder, truth)
    if pngs is None:
        pngs = kit.render_figures(figure_jobs(res))
    return write_pages(res, folder, pngs, truth)


def write_tables(res: IdentificationResult, folder: Path, truth: dict | None = None) -> Path:
    """The report's parts that need no plot: ``report.xlsx`` and ``identification.json`` in
    ``folder`` (made if missing), so that they can be written while the plots are drawn."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    write_xlsx(res, folder / "report.xlsx", truth)
    doc = {**res.to_json(), "method": res.method}
    if res.diagnostics is not None:
        doc.update(fit=res.fit_json(), choices=list(res.choices),
                   learning_rate=res.extra.get("learning_rate"), **res.road_json())
    kit.write_text(folder / "identification.json", json.dumps(doc, indent=2))
    return folder


def write_pages(res: IdentificationResult, folder: Path, pngs: dict[str, bytes],
                truth: dict | None = None) -> Path:
    """The plots (PNG bytes from :func:`figure_jobs`) and ``report.html`` in ``folder``."""
    folder = Path(folder)
    kit.write_pngs(pngs, folder, suffix="")
    kit.write_text(folder / "report.html", render_html(res, pngs, truth))
    return folder


def write_failure(failure, folder: Path) -> Path:
    """Fill ``folder`` for a run that could not be identified: ``report.html`` (the reason
    and, when known, the misfit per sensor) and ``failure.json``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    body = [kit.paragraph(f"Run {failure.run_id} could not be identified: {failure.reason}")]
    if failure.misfit:
        df = pd.DataFrame({"sensor": list(failure.misfit),
                           "residual RMS / record RMS": list(failure.misfit.values())})
        body.append(kit.html_table(df))
    kit.write_text(folder / "report.html",
                   kit.page(f"identification {failure.run_id}", body,
                            heading=f"Vehicle identification, run {failure.run_id}: failed"))
    kit.write_text(folder / "failure.json", json.dumps(failure.to_json(), indent=2))
    return folder
