"""Plots of a VBI passage (PNG). Only the CLI layer calls these."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from fe_update.vbi.solver import VBIResponse


def plot_response(res: VBIResponse, labels, out_dir: Path, road=None) -> list[Path]:
    """Deflection, acceleration, contact force (vs static) and road profile plots (sample 0,
    with the batch mean +- std band when the batch has more than one member)."""
    out_dir = Path(out_dir)
    files = []
    t = res.time_s
    for name, data, unit in (
        ("deflection", res.disp_m * 1e3, "deflection (mm, down +)"),
        ("acceleration", res.acc_m_s2, "acceleration (m/s2, down +)"),
    ):
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for j, lab in enumerate(labels):
            ax.plot(t, data[:, :, j].mean(0), label=f"x = {lab} m")
            if data.shape[0] > 1:
                m, s = data[:, :, j].mean(0), data[:, :, j].std(0)
                ax.fill_between(t, m - s, m + s, alpha=0.25)
        ax.set_xlabel("time from entrance (s)")
        ax.set_ylabel(unit)
        ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        files.append(out_dir / f"{name}.png")
        fig.savefig(files[-1], dpi=110)
        plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for w, name in enumerate(res.wheel_names):
        (line,) = ax.plot(t, res.contact_N[:, :, w].mean(0) / 1e3, label=name)
        ax.axhline(res.static_load_N[:, w].mean() / 1e3, color=line.get_color(), ls="--", lw=0.8)
    ax.set_xlabel("time from entrance (s)")
    ax.set_ylabel("contact force (kN), static dashed")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    files.append(out_dir / "contact_forces.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    if road is not None:
        fig, ax = plt.subplots(figsize=(7, 3.0))
        ax.plot(road.x_m, road.elevation_m[0, 0] * 1e3, lw=0.8, label="left track")
        ax.plot(road.x_m, road.elevation_m[0, 1] * 1e3, lw=0.8, label="right track")
        ax.set_xlabel("chainage x (m), bridge from 0")
        ax.set_ylabel("elevation (mm, up +)")
        ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        files.append(out_dir / "profile.png")
        fig.savefig(files[-1], dpi=110)
        plt.close(fig)
    return files
