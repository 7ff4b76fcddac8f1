"""PNG figures of an OMA result: stabilisation diagram and singular-value spectrum."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from fe_update.oma.identify import OMAResult
from fe_update.report import kit

DPI = 120


def _db(values: np.ndarray) -> np.ndarray:
    """10 log10 of a PSD-like quantity ((m/s2)^2/Hz), floored to avoid log(0)."""
    return 10.0 * np.log10(np.maximum(values, np.finfo(float).tiny))


def _freq_limit(result: OMAResult) -> float:
    f = result.stabilisation.frequencies_hz
    top = max(float(f.max()) if f.size else 0.0, float(result.frequencies_hz.max(initial=0.0)))
    return min(1.1 * top if top > 0 else result.sampling_rate_hz / 2, result.sampling_rate_hz / 2)


def plot_stabilisation(result: OMAResult, path: str | Path) -> Path:
    """Stabilisation diagram: poles by model order vs frequency, s1 of the PSD overlaid.

    Unstable poles are small grey dots, stable physical poles green, poles of a selected mode
    blue; each selected mode is a vertical dashed line labelled with its frequency.
    """
    s = result.stabilisation
    fig, ax = plt.subplots(figsize=(10, 6))
    other = ~s.stable
    chosen = s.mode_index >= 0
    ax.plot(s.frequencies_hz[other], s.orders[other], ".", color="0.7", ms=3, label="pole")
    ax.plot(s.frequencies_hz[s.stable & ~chosen], s.orders[s.stable & ~chosen], "o",
            mfc="none", color="tab:green", ms=5, label="stable pole")
    ax.plot(s.frequencies_hz[chosen], s.orders[chosen], "o", color="tab:blue", ms=4,
            label="pole of a selected mode")
    for k, f in enumerate(result.frequencies_hz):
        ax.axvline(f, color="tab:red", ls="--", lw=1, label="selected mode" if k == 0 else None)
        ax.text(f, 1.01, f"{f:.2f}", transform=ax.get_xaxis_transform(), rotation=90,
                ha="center", va="bottom", fontsize=8, color="tab:red")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("model order")
    ax.set_xlim(0, _freq_limit(result))
    ax.grid(True, alpha=0.4)
    ax2 = ax.twinx()
    spec = result.spectrum
    ax2.plot(spec.frequencies_hz, _db(spec.singular_values[0]), color="k", lw=0.8,
             label="first singular value of PSD")
    ax2.set_ylabel("s1 (dB re 1 (m/s²)²/Hz)")
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="upper left", fontsize=8)
    ax.set_title("SSI-cov stabilisation diagram", pad=28)
    fig.tight_layout()
    return _save(fig, path)


def plot_singular_values(result: OMAResult, path: str | Path) -> Path:
    """All singular values of the output PSD matrix (dB) with the selected frequencies."""
    spec = result.spectrum
    fig, ax = plt.subplots(figsize=(10, 5))
    for i, sv in enumerate(spec.singular_values):
        ax.plot(spec.frequencies_hz, _db(sv), lw=1.0 if i == 0 else 0.7,
                color="k" if i == 0 else None, label=f"s{i + 1}" if i < 4 else None)
    for k, f in enumerate(result.frequencies_hz):
        ax.axvline(f, color="tab:red", ls="--", lw=1, label="selected mode" if k == 0 else None)
    ax.set_xlim(0, _freq_limit(result))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("singular value (dB re 1 (m/s²)²/Hz)")
    ax.set_title("FDD: singular values of the PSD matrix")
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    return _save(fig, path)


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.write_bytes(kit.figure_png(fig, DPI))
    return path


def write_plots(result: OMAResult, folder: str | Path) -> list[Path]:
    """Write ``stabilisation.png`` and ``singular_values.png`` into an existing folder."""
    folder = Path(folder)
    return [
        plot_stabilisation(result, folder / "stabilisation.png"),
        plot_singular_values(result, folder / "singular_values.png"),
    ]
