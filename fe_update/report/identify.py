"""Identification report: PNG plots, ``report.xlsx`` and a self-contained ``report.html``.

Only this layer (and the CLI) touches files. Everything is written into a temporary folder
beside ``out_dir`` which is then renamed into place, so a failed run leaves nothing half-written.
"""

from __future__ import annotations

import base64
import html
import json
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from fe_update.identify.result import IdentificationResult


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
    return pd.DataFrame(rows)


def _plot_progressive(res: IdentificationResult, path: Path) -> None:
    p = len(res.names)
    ncol = 2 if p > 1 else 1
    nrow = int(np.ceil(p / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(6 * ncol, 2.6 * nrow), squeeze=False)
    for i, ax in enumerate(axes.flat):
        if i >= p:
            ax.axis("off")
            continue
        m, s = res.history_mean[:, i], res.history_std[:, i]
        ax.fill_between(res.time_s, m - 2 * s, m + 2 * s, color="C0", alpha=0.25,
                        label="mean +- 2 std")
        ax.plot(res.time_s, m, color="C0", label="posterior mean")
        ax.set_title(f"{res.names[i]} ({res.aliases[i]})", fontsize=9)
        ax.set_xlabel("time since entry (s)")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_ess(res: IdentificationResult, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 2.8))
    ax.plot(res.time_s, res.ess, lw=1)
    r = res.resampled
    ax.plot(res.time_s[r], res.ess[r], "r.", ms=3, label="resampled after this step")
    ax.set_xlabel("time since entry (s)")
    ax.set_ylabel("ESS")
    ax.set_title(f"effective sample size (N = {res.n_particles})")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_forces(res: IdentificationResult, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 3.2))
    for j, lab in enumerate(res.wheel_labels):
        ax.plot(res.time_s, res.contact_force_N[:, j] / 1e3, color=f"C{j}", label=lab)
        ax.axhline(res.static_wheel_load_N[j] / 1e3, color=f"C{j}", ls="--", lw=0.8)
    ax.set_xlabel("time since entry (s)")
    ax.set_ylabel("interaction force (kN)")
    ax.set_title("re-simulated axle forces (posterior mean); dashed: static loads")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_acc(res: IdentificationResult, path: Path) -> None:
    s = len(res.sensor_ids)
    fig, axes = plt.subplots(s, 1, figsize=(7, 2.4 * s), squeeze=False)
    for j, ax in enumerate(axes[:, 0]):
        ax.plot(res.time_s, res.measured_acc_m_s2[:, j], color="0.6", lw=0.8, label="measured")
        ax.plot(res.time_s, res.predicted_acc_m_s2[:, j], color="C3", lw=1,
                label="predicted (posterior mean)")
        ax.set_title(f"sensor {res.sensor_ids[j]}", fontsize=9)
        ax.set_ylabel("acc (m/s2)")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time since entry (s)")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


PLOTS = {"progressive_estimates.png": _plot_progressive, "ess.png": _plot_ess,
         "axle_forces.png": _plot_forces, "acceleration_fit.png": _plot_acc}


def _write_xlsx(res: IdentificationResult, path: Path, truth: dict | None) -> None:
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
    info = pd.DataFrame({"key": ["run", "vehicle_model", "particles", "seed", "log_likelihood"]
                         + [f"noise_std_m_s2_{s}" for s in res.sensor_ids],
                         "value": [res.run_id, res.vehicle_model, res.n_particles, res.seed,
                                   res.log_likelihood] + list(res.noise_std_m_s2)})
    with pd.ExcelWriter(path, engine="openpyxl") as xw:
        parameter_table(res, truth).to_excel(xw, sheet_name="parameters", index=False)
        pd.DataFrame(hist).to_excel(xw, sheet_name="progressive", index=False)
        pd.DataFrame(forces).to_excel(xw, sheet_name="axle_forces", index=False)
        pd.DataFrame(acc).to_excel(xw, sheet_name="acceleration", index=False)
        info.to_excel(xw, sheet_name="info", index=False)


def _write_html(res: IdentificationResult, folder: Path, truth: dict | None) -> None:
    table = parameter_table(res, truth).to_html(index=False, float_format=lambda v: f"{v:.5g}",
                                                na_rep="")
    imgs = []
    for name in PLOTS:
        data = base64.b64encode((folder / name).read_bytes()).decode("ascii")
        imgs.append(f'<h2>{html.escape(name[:-4].replace("_", " "))}</h2>'
                    f'<img src="data:image/png;base64,{data}" alt="{html.escape(name)}">')
    fixed = ", ".join(f"{k} = {v:.4g}" for k, v in res.fixed.items()) or "none"
    doc = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>identification "
           f"{html.escape(res.run_id)}</title><style>body{{font-family:sans-serif;margin:2em}}"
           f"table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:3px 6px}}"
           f"img{{max-width:100%}}</style></head><body>"
           f"<h1>Vehicle identification, run {html.escape(res.run_id)}, Model-"
           f"{res.vehicle_model}</h1><p>Bootstrap particle filter, {res.n_particles} particles, "
           f"seed {res.seed}. Held at nominal values: {html.escape(fixed)}.</p>{table}"
           + "".join(imgs) + "</body></html>")
    (folder / "report.html").write_text(doc, encoding="utf-8")


def write_report(res: IdentificationResult, out_dir: Path, truth: dict | None = None,
                 json_path: Path | None = None, inputs=()) -> Path:
    """Write plots, ``report.xlsx``, ``report.html`` and ``identification.json`` into
    ``out_dir`` atomically (temp folder, then rename; an existing ``out_dir`` is replaced).
    ``json_path`` (optional) receives the same JSON document, also written via a temp file."""
    from fe_update.outputs import staged_folder

    out_dir = Path(out_dir)
    doc = json.dumps(res.to_json(), indent=2)
    with staged_folder(out_dir, inputs) as tmp:
        for name, fn in PLOTS.items():
            fn(res, tmp / name)
        _write_xlsx(res, tmp / "report.xlsx", truth)
        _write_html(res, tmp, truth)
        (tmp / "identification.json").write_text(doc, encoding="utf-8")
    if json_path is not None:
        json_path = Path(json_path)
        tmp_json = json_path.with_name(f".{json_path.name}.tmp")
        tmp_json.write_text(doc, encoding="utf-8")
        os.replace(tmp_json, json_path)
    return out_dir
