"""Plots of a VBI passage (PNG), written into the folder the command gives."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from fe_update.report import kit
from fe_update.vbi.solver import VBIResponse

#: label of the time axis of the response plots
_TIME = "time from entrance (s)"


def _legend_beside(ax) -> None:
    """The legend right of the axes: it never covers a curve, and matplotlib need not search
    long histories for the best place (it warned that "best" was slow on them)."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    path.write_bytes(kit.figure_png(fig, 110))
    return path


def _station_plot(t, data, labels, ylabel: str) -> plt.Figure:
    """``data (batch, n, stations)``: the batch mean per station, +- std band for a batch."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for j, lab in enumerate(labels):
        ax.plot(t, data[:, :, j].mean(0), label=f"x = {lab} m")
        if data.shape[0] > 1:
            m, s = data[:, :, j].mean(0), data[:, :, j].std(0)
            ax.fill_between(t, m - s, m + s, alpha=0.25)
    kit.finish_axes(ax, _TIME, ylabel)
    _legend_beside(ax)
    return fig


def _contact_plot(res: VBIResponse) -> plt.Figure:
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for w, name in enumerate(res.wheel_names):
        (line,) = ax.plot(res.time_s, res.contact_N[:, :, w].mean(0) / 1e3, label=name)
        ax.axhline(res.static_load_N[:, w].mean() / 1e3, color=line.get_color(), ls="--", lw=0.8)
    kit.finish_axes(ax, _TIME, "contact force (kN), static dashed")
    _legend_beside(ax)
    return fig


def _profile_plot(road) -> plt.Figure:
    fig, ax = plt.subplots(figsize=(7, 3.0))
    ax.plot(road.x_m, road.elevation_m[0, 0] * 1e3, lw=0.8, label="left track")
    ax.plot(road.x_m, road.elevation_m[0, 1] * 1e3, lw=0.8, label="right track")
    kit.finish_axes(ax, "chainage x (m), bridge from 0", "elevation (mm, up +)")
    _legend_beside(ax)
    return fig


def plot_response(res: VBIResponse, labels, out_dir: Path, road=None) -> list[Path]:
    """Deflection, acceleration, contact force (vs static) and road profile plots (sample 0,
    with the batch mean +- std band when the batch has more than one member)."""
    out_dir = Path(out_dir)
    t = res.time_s
    files = [_save(_station_plot(t, res.disp_m * 1e3, labels, "deflection (mm, down +)"),
                   out_dir / "deflection.png"),
             _save(_station_plot(t, res.acc_m_s2, labels, "acceleration (m/s2, down +)"),
                   out_dir / "acceleration.png"),
             _save(_contact_plot(res), out_dir / "contact_forces.png")]
    if road is not None:
        files.append(_save(_profile_plot(road), out_dir / "profile.png"))
    return files
