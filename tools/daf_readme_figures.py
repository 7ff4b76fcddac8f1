"""Refresh the README's DAF figures and trend table from a run of the shipped studies.

Runs the span x speed studies (heavy decks whose f1 follows the span relation: Model-1 on
class A and on class B, Model-2; the light beam of fixed section on class C), the model
comparison (approach settlement) and the FE study of the calibrated example bridge, with ``--samples`` road samples per cell (paired: the same
samples in every cell), writes ``docs/figures/*.png`` and prints the trend rows (± standard
error) in the README's table format.

    python tools/daf_readme_figures.py [--samples 100] [--jobs 2] [--scheduler ADDRESS]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fe_update.daf.studies import run_study
from fe_update.daf.study_file import load_study
from fe_update.parallel import scheduler_address
from fe_update.report import kit

SPAN_STUDIES = {
    "Model-1, class A, f1 = 95.4 L^-0.933": ("span_speed_model1.toml", {}),
    "Model-1, class B, f1 = 95.4 L^-0.933": ("span_speed_model1.toml", {"class_": "B"}),
    "Model-2, class A, f1 = 95.4 L^-0.933": ("span_speed_model2.toml", {}),
    "Model-1, class C, light beam of fixed section": ("span_speed_light_beam_class_c.toml", {}),
}


def _figure_daf_vs_span(results: dict) -> bytes:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.6, 4.2))
    for label, (res, _) in results.items():
        t = res.table
        v = 60.0 if 60.0 in set(t.speed_kmh) else min(t.speed_kmh)
        row = t[t.speed_kmh == v].sort_values("span_m_grid")
        ax.errorbar(row.span_m_grid, row.daf_mean, yerr=row.daf_se, marker="o", ms=3,
                    capsize=2, label=f"{label} ({v:g} km/h)")
    kit.finish_axes(ax, "span (m)", "mean DAF (± 1 se)", "DAF vs span: heavy decks vs the "
                    "seed's light beam", title_size=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return kit.figure_png(fig, 110)


def _figure_girders(res) -> bytes:
    """Left: DAF per girder vs lane on class B; right: the governing girder's DAF per class
    with the OHBDC value (at the FE first flexural frequency) and AASHTO."""
    import matplotlib.pyplot as plt

    t = res.table
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.6, 4.0))
    g = sorted(c for c in t.columns if c.startswith("daf_mean_g"))
    row = t[t.road_class == "B"].sort_values("lane_y_m")
    for i, col in enumerate(g):
        a.errorbar(row.lane_y_m, row[col], yerr=row[col.replace("mean", "se")], marker="o",
                   ms=3, capsize=2, label=f"girder {i + 1}")
    kit.finish_axes(a, "lane centreline y (m)", "girder moment DAF (± 1 se)",
                    "Per girder, class B", title_size=10)
    a.legend(fontsize=7)
    for c in sorted(set(t.road_class)):
        row = t[t.road_class == c].sort_values("lane_y_m")
        b.errorbar(row.lane_y_m, row.daf_mean, yerr=row.daf_se, marker="o", ms=3, capsize=2,
                   label=f"class {c}")
    for code, style in (("code_OHBDC 1983", "-."), ("code_AASHTO LRFD", "--")):
        b.axhline(float(t[code].iloc[0]), color="grey", ls=style, lw=1,
                  label=code.removeprefix("code_"))
    kit.finish_axes(b, "lane centreline y (m)", "DAF of the governing girder (± 1 se)",
                    "Governing girder, per roughness class", title_size=10)
    b.legend(fontsize=7)
    fig.suptitle("Calibrated example bridge, Model-3: girder moment DAF vs lane", fontsize=10)
    fig.tight_layout()
    return kit.figure_png(fig, 110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--scheduler", default=None)
    a = ap.parse_args(argv)
    scheduler = scheduler_address(a.scheduler)
    results = {}
    print("| trend | setting | ours (± 1 se, paired samples) |")
    for label, (name, road) in SPAN_STUDIES.items():
        study = load_study(ROOT / "studies" / name, samples=a.samples, jobs=a.jobs)
        study = study.model_copy(update={"road": study.road.model_copy(update=road)})
        res = run_study(study, scheduler=scheduler)
        results[label] = (res, None)
        tr = res.trends[res.trends.trend.str.startswith("DAF change, span")]
        parts = [f"{r.change_pct:+.1f} ± {r.se_pct:.1f} % ({r['speed (km/h)']} km/h)"
                 for _, r in tr.iterrows()]
        print(f"| DAF, span 15 → 35 m | {label}, {a.samples} samples | {'; '.join(parts)} |")
        if name == "span_speed_model2.toml":
            sp = res.trends[res.trends.trend.str.startswith("DAF change, speed")]
            parts = [f"{r.change_pct:+.1f} ± {r.se_pct:.1f} % (L {r['span (m)']} m)"
                     for _, r in sp.iterrows()]
            print(f"| DAF, speed 40 → 80 km/h | {label}, {a.samples} samples | "
                  f"{'; '.join(parts)} |")
    comp = run_study(load_study(ROOT / "studies" / "model_comparison.toml", samples=a.samples,
                                jobs=a.jobs), scheduler=scheduler)
    for _, r in comp.acceptance.iterrows():
        print(f"| {r.trend} | {a.samples} samples | {r['this run (± 1 se)']} |")
    fe = run_study(load_study(ROOT / "studies" / "fe_example_lanes.toml", samples=a.samples,
                              jobs=a.jobs), base_dir=ROOT / "studies", scheduler=scheduler)
    out = ROOT / "docs" / "figures"
    kit.write_pngs({"daf_vs_span_heavy_vs_light": _figure_daf_vs_span(results),
                    "daf_per_girder_example_bridge": _figure_girders(fe)}, out)
    gov = fe.table[["lane_y_m", "road_class", "daf_mean", "daf_se", "code_OHBDC 1983"]]
    print(gov.to_string(index=False))
    print(f"figures written to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
