"""Benchmark of operational modal analysis: 12 channels x 30,000 samples (300 s at 100 Hz).

Bridge-like record from ``simulate_ambient``: 6 modes 3-12 Hz (bending / torsion shapes at
3 girder lines x 4 stations), 2 % damping, 5 % sensor noise. Prints the time of each step
(workbook read if ``field_data/example_bridge.xlsx`` exists, SSI-cov, FDD, automatic
selection, and ``identify_modes`` end to end) beside the accuracy against the simulated
modes (the reference). Targets (issue 12): SSI <= 2.3 s on 12 x 30k (2.33 s before issue 12),
< 10 s in total. Also times the FE-guided identification of the shipped example workbook
(12 x 90,000 samples, 15 minutes of traffic) with the model file's FE guide, wall and CPU.

Run: ``python benchmarks/oma_example.py``
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pyoma2.algorithms import FDD, SSI
from pyoma2.setup.single import SingleSetup

from fe_update.oma import identify_modes, pair_modes, simulate_ambient
from fe_update.oma.identify import fdd_segment_length, quiet_pyoma
from fe_update.oma.selection import Poles, select_modes

FREQS = np.array([3.1, 4.4, 6.2, 8.0, 9.9, 11.8])
ZETA = np.full(6, 0.02)


def bridge_shapes() -> np.ndarray:
    """(6, 12) shapes: bending/torsion of half-waves 1-3 at y = -1, 0, 1 and x = .2..0.8 L."""
    x = np.linspace(0.2, 0.8, 4)
    y = np.array([-1.0, 0.0, 1.0])
    xx, yy = np.meshgrid(x, y)
    out = []
    for n in (1, 2, 3):
        out.append(np.sin(n * np.pi * xx).ravel())
        out.append((np.sin(n * np.pi * xx) * yy).ravel())
    return np.array(out)  # b1, t1, b2, t2, b3, t3: the order of the ascending FREQS


class _Record:
    def __init__(self, data, fs):
        self.data = data
        self.sampling_rate_hz = fs
        self.sensor_ids = tuple(f"S{i + 1:02d}" for i in range(data.shape[1]))


def guided_example(example: Path) -> None:
    """FE-guided identification of the example workbook's 15-minute ambient record."""
    if not example.exists():
        return
    from fe_update.model import load_model
    from fe_update.oma import fe_guide
    from fe_update.workbook import read_workbook

    wb = read_workbook(example)
    guide = fe_guide(load_model(ROOT / "models" / "example_bridge.toml"), wb.sensor_xy,
                     max_hz=40.0)
    t0, c0 = time.perf_counter(), time.process_time()
    res = identify_modes(wb.ambient, guide_frequencies_hz=guide.frequencies_hz,
                         guide_shapes=guide.shapes)
    print(f"example workbook {wb.ambient.data.shape}, FE-guided: {time.perf_counter() - t0:6.2f}"
          f" s wall, {time.process_time() - c0:6.2f} s CPU, {res.frequencies_hz.size} modes "
          f"({int(res.guided.sum())} recovered with the guide)")


def main() -> None:
    rng = np.random.default_rng(2024)
    shapes = bridge_shapes()
    _, acc = simulate_ambient(FREQS, ZETA, shapes, 300.0, 100.0, rng)
    record = _Record(acc, 100.0)
    print(f"record: {acc.shape[1]} channels x {acc.shape[0]} samples")

    example = ROOT / "field_data" / "example_bridge.xlsx"
    if example.exists():
        from fe_update.workbook import read_workbook

        t0 = time.perf_counter()
        wb = read_workbook(example)
        print(f"read {example.name}: {time.perf_counter() - t0:6.2f} s "
              f"({wb.ambient.data.shape if wb.ambient is not None else 'no ambient'})")
    else:
        print("read workbook: skipped (field_data/example_bridge.xlsx not found)")

    t0 = time.perf_counter()
    res = identify_modes(record)
    t_total = time.perf_counter() - t0

    # the same steps one by one, with the parameters identify_modes chose
    setup = SingleSetup(acc - acc.mean(axis=0), fs=100.0)
    ssi = SSI(name="SSIcov", method="cov", br=res.block_rows, ordmax=res.max_order, step=2,
              hc={"xi_max": 1.0, "mpc_lim": None, "mpd_lim": None, "CoV_max": None})
    fdd = FDD(name="FDD", nxseg=fdd_segment_length(acc.shape[0]), method_SD="per")
    setup.add_algorithms(ssi, fdd)
    with quiet_pyoma():
        t0, c0 = time.perf_counter(), time.process_time()
        setup.run_by_name("SSIcov")
        t_ssi = time.perf_counter() - t0
        c_ssi = time.process_time() - c0
        t0 = time.perf_counter()
        setup.run_by_name("FDD")
        t_fdd = time.perf_counter() - t0
    s = res.stabilisation
    poles = Poles(s.orders, s.frequencies_hz, s.damping_ratios, s.shapes)
    t0 = time.perf_counter()
    select_modes(poles, n_orders=res.max_order // 2)
    t_sel = time.perf_counter() - t0

    print(f"SSI-cov (pyOMA2, br={res.block_rows}, orders 0..{res.max_order}): {t_ssi:6.2f} s  "
          f"wall, {c_ssi:6.2f} s CPU (target <= 2.3 s; 2.33 s before issue 12)")
    print(f"FDD (pyOMA2, nxseg={fdd_segment_length(acc.shape[0])}):            {t_fdd:6.2f} s")
    print(f"automatic selection ({poles.orders.size} poles):              {t_sel:6.2f} s")
    print(f"identify_modes end to end (incl. decimation):  {t_total:6.2f} s  (target < 10 s)")
    t0 = time.perf_counter()
    banded = identify_modes(record, freq_range_hz=(2.0, 12.5))
    print(f"identify_modes with freq_range_hz=(2, 12.5):   {time.perf_counter() - t0:6.2f} s  "
          f"(decimated to {banded.sampling_rate_hz:g} Hz, br={banded.block_rows}, "
          f"{banded.frequencies_hz.size} modes)")
    guided_example(example)
    pairing = pair_modes(res.shapes, shapes, measured_freqs=res.frequencies_hz, fe_freqs=FREQS)
    print(f"reference: {FREQS.size} simulated modes; identified {res.frequencies_hz.size}, "
          f"paired {len(pairing.pairs)}")
    print(f"{'true f Hz':>9}  {'OMA f Hz':>8}  {'df %':>6}  {'true z %':>8}  {'OMA z %':>7}  "
          f"{'MAC':>6}")
    for m, t, mac in pairing.pairs:
        print(f"{FREQS[t]:>9.3f}  {res.frequencies_hz[m]:>8.3f}  "
              f"{100 * (res.frequencies_hz[m] / FREQS[t] - 1):>6.3f}  {100 * ZETA[t]:>8.2f}  "
              f"{100 * res.damping_ratios[m]:>7.2f}  {mac:>6.4f}")


if __name__ == "__main__":
    main()
