"""Benchmark: peak memory of a DAF cell of 10^5 passages (samples streamed in chunks).

Case: a Model-1 truck at 60 km/h over a 20 m analytical beam (4 modes), class B roughness,
deflection DAF at midspan. Ours: ``run_cell`` with its samples streamed through the VBI solver
in chunks of at most ``MEMORY_BUDGET_BYTES`` of response history. Reference, same run: the
same cell as ONE batch of all its samples (the budget lifted, what a cell did before), on
REFERENCE_SAMPLES samples and extrapolated linearly to 10^5. Each runs in its own subprocess;
peak resident memory from ``resource.getrusage`` (ru_maxrss). Target: below 2 GB for 10^5.

    python benchmarks/daf_memory.py [n_samples]
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

REFERENCE_SAMPLES = 4000
def _study(samples: int):
    from fe_update.daf.study_file import load_study, parse_study

    truck = load_study(ROOT / "studies" / "span_speed_model1.toml").vehicle.model_dump()
    return parse_study({
        "study": {"type": "response_statistics", "samples": samples, "seed": 1},
        "bridge": {"span_m": 20.0, "EI_Nm2": 2.0e10, "mass_kg_m": 8.0e3, "modes": 4},
        "vehicle": {k: v for k, v in truck.items() if v is not None},
        "road": {"class": "B", "approach_m": 5.0, "band_cycles_m": [0.05, 1.0], "dx_m": 0.1},
        "solver": {"f_cap_hz": 20.0, "min_steps": 100}})


def worker(samples: int, one_batch: bool) -> dict:
    import numpy as np

    from fe_update.daf import cells

    if one_batch:
        cells.MEMORY_BUDGET_BYTES = 1e18  # one chunk: all samples in one VBI batch
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0, c0 = time.perf_counter(), time.process_time()
    cell = cells.run_cell(_study(samples), np.random.default_rng(3))
    return {"wall": time.perf_counter() - t0, "cpu": time.process_time() - c0,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "start_mb": before / 1024, "daf": cell.daf.mean, "se": cell.daf.se}


def _run(samples: int, one_batch: bool) -> dict:
    out = subprocess.run([sys.executable, __file__, "--worker", str(samples), str(int(one_batch))],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(n: int = 100_000) -> None:
    ours = _run(n, False)
    ref = _run(REFERENCE_SAMPLES, True)
    per_sample = (ref["peak_mb"] - ref["start_mb"]) / REFERENCE_SAMPLES
    print(f"DAF cell of {n} Model-1 passages (20 m beam, class B), samples streamed in chunks:")
    print(f"  ours: peak RSS {ours['peak_mb']:.0f} MB ({ours['start_mb']:.0f} MB before the cell)"
          f", {ours['wall']:.1f} s wall, {ours['cpu']:.1f} s CPU; DAF {ours['daf']:.4f} ± "
          f"{ours['se']:.4f} (target < 2048 MB: "
          f"{'met' if ours['peak_mb'] < 2048 else 'NOT met'})")
    print(f"  reference, one batch of all samples: {REFERENCE_SAMPLES} samples peak RSS "
          f"{ref['peak_mb']:.0f} MB -> {per_sample:.3f} MB per sample, extrapolated to {n}: "
          f"{ref['start_mb'] + per_sample * n:.0f} MB")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--worker":
        print(json.dumps(worker(int(sys.argv[2]), bool(int(sys.argv[3])))))
    else:
        main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
