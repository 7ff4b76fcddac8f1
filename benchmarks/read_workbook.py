"""Read time of a field-test workbook: openpyxl vs calamine (and "auto") side by side.

Writes a workbook with 12 sensors x 30,000 samples (ambient, 100 Hz, 5 min: the size of the
issue-12 target, read <= 1.5 s; 1.52 s before issue 12) into a temporary folder; with
``--example`` it reads ``field_data/example_bridge.xlsx`` instead (now 12 x 90,000 samples,
15 minutes, plus the runs). Reference measured in the same run: the openpyxl engine (pandas'
default). Also times the zip/XML safety scan on its own, prints CPU times (the steadier
figure on a shared machine), and checks that both engines return identical arrays.

    python benchmarks/read_workbook.py [--repeat 3] [--samples 30000] [--sensors 12]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from a checkout (the package is not installed)
    sys.path.insert(0, str(ROOT))

from fe_update.cli import seed as seed_arg
from fe_update.workbook import (
    FieldWorkbook,
    Record,
    Sensor,
    TestInfo,
    read_workbook,
    write_workbook,
)
from fe_update.workbook.container import check_xlsx_container

EXAMPLE = ROOT / "field_data" / "example_bridge.xlsx"


def synthetic(path: Path, n_samples: int, n_sensors: int, rng: np.random.Generator) -> None:
    fs = 100.0
    ids = tuple(f"A{i + 1:02d}" for i in range(n_sensors))
    sensors = tuple(Sensor(s, 2.0 * i, (-1.0) ** i) for i, s in enumerate(ids))
    t = np.arange(n_samples) / fs
    data = 1e-3 * rng.standard_normal((n_samples, n_sensors))
    wb = FieldWorkbook(
        path=str(path),
        test_info=TestInfo("synthetic", "2024-05-01", fs, "m/s2"),
        sensors=sensors,
        ambient=Record("ambient", t, data, ids, fs),
    )
    write_workbook(path, wb)


CPU_TIMES: dict = {}


def best_of(repeat: int, func, label: str = "") -> tuple[float, object]:
    times, cpu, result = [], [], None
    for _ in range(repeat):
        start, c0 = time.perf_counter(), time.process_time()
        result = func()
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - c0)
    CPU_TIMES[label] = min(cpu)
    return min(times), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--samples", type=int, default=30_000)
    parser.add_argument("--sensors", type=int, default=12)
    parser.add_argument("--seed", type=seed_arg, default=0)
    parser.add_argument(
        "--example", action="store_true", help="read field_data/example_bridge.xlsx instead"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        if EXAMPLE.exists() and args.example:
            path = EXAMPLE
        else:
            path = Path(tmp) / "bench.xlsx"
            start = time.perf_counter()
            synthetic(path, args.samples, args.sensors, np.random.default_rng(args.seed))
            print(f"wrote {path.name} in {time.perf_counter() - start:.2f} s (write_workbook)")
        size = path.stat().st_size / 1024**2
        scan, _ = best_of(args.repeat, lambda: check_xlsx_container(path))
        results = {}
        for engine in ("openpyxl", "calamine", "auto"):
            results[engine] = best_of(args.repeat, lambda e=engine: read_workbook(path, e), engine)
        wb = results["openpyxl"][1]
        n, m = wb.ambient.data.shape if wb.ambient is not None else (0, len(wb.sensors))
        print(
            f"workbook: {path.name}, {size:.1f} MiB, ambient {n} samples x {m} sensors, "
            f"{len(wb.runs)} runs; best of {args.repeat}"
        )
        print(f"{'engine':<10} {'read s':>8} {'CPU s':>8} {'vs openpyxl':>12}")
        ref = results["openpyxl"][0]
        for engine, (seconds, _) in results.items():
            print(f"{engine:<10} {seconds:8.3f} {CPU_TIMES[engine]:8.3f} {ref / seconds:11.1f}x")
        if not args.example:
            print(f"target (issue 12, 12 x 30k): auto <= 1.5 s; before issue 12: 1.52 s -> "
                  f"now {results['auto'][0]:.2f} s wall, {CPU_TIMES['auto']:.2f} s CPU")
        print(f"zip/XML safety scan alone: {scan:.3f} s (included in every read above)")
        a, b = results["openpyxl"][1], results["calamine"][1]
        same = all(
            x.record.data.tobytes() == y.record.data.tobytes() for x, y in zip(a.runs, b.runs)
        ) and (a.ambient is None or a.ambient.data.tobytes() == b.ambient.data.tobytes())
        print(f"openpyxl and calamine arrays identical: {same}")


if __name__ == "__main__":
    main()
