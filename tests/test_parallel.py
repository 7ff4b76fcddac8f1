"""Units of work on a Dask cluster (fe_update/parallel.py): the same numbers as a serial run,
also when a worker dies mid-run. Reference: the serial computation in this process."""

import os
import signal
import threading
import time

import numpy as np
import pytest

from fe_update.daf.studies import span_speed
from fe_update.daf.study_file import parse_study
from fe_update.parallel import SCHEDULER_ENV, map_units, scheduler_address
from tests.daf.trucks import MODEL1

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as c:
        yield c


def _study(samples=6, spans=(15.0, 22.0, 30.0), speeds=(50.0, 90.0)):
    return parse_study({
        "study": {"type": "span_speed", "samples": samples, "seed": 9},
        "bridge": {"span_m": 25.0, "EI_Nm2": 3.5e10, "mass_kg_m": 1.0e4, "modes": 3},
        "vehicle": MODEL1, "road": {"approach_m": 5.0, "band_cycles_m": [0.05, 1.5],
                                    "dx_m": 0.1},
        "grid": {"spans_m": list(spans), "speeds_kmh": list(speeds)},
    })


def _power(shared, x):
    return shared * np.arange(4.0) ** x


def test_scheduler_address_from_option_or_environment(monkeypatch):
    monkeypatch.setenv(SCHEDULER_ENV, "tcp://example:8786")
    assert scheduler_address(None) == "tcp://example:8786"
    assert scheduler_address("tcp://other:1") == "tcp://other:1"
    assert scheduler_address("") is None
    monkeypatch.delenv(SCHEDULER_ENV)
    assert scheduler_address(None) is None


def test_map_units_in_order_everywhere(cluster):
    """Serial, two joblib processes and the 2-worker cluster give the same list in order."""
    serial = map_units(_power, range(7), shared=2.0)
    for out in (map_units(_power, range(7), shared=2.0, jobs=2),
                map_units(_power, range(7), shared=2.0, scheduler=cluster.scheduler_address)):
        assert len(out) == 7
        for a, b in zip(serial, out):
            assert np.array_equal(a, b)


def test_daf_cells_on_a_cluster_equal_serial(cluster):
    """A span x speed study (6 cells) on the 2-worker cluster: every number of the results
    table bit-identical to the serial run."""
    serial = span_speed(_study()).table
    remote = span_speed(_study(), scheduler=cluster.scheduler_address).table
    num = serial.select_dtypes("number").columns
    assert np.array_equal(serial[num].to_numpy(), remote[num].to_numpy())


def test_a_killed_worker_is_retried_with_the_same_numbers(cluster):
    """A worker process is killed (SIGKILL) while the study's cells run: the scheduler runs
    its tasks again elsewhere and the study completes, bit-identical to the serial run."""
    study = _study(samples=24, spans=(15.0, 20.0, 25.0, 30.0), speeds=(50.0, 70.0, 90.0))
    serial = span_speed(study).table
    out = {}
    thread = threading.Thread(target=lambda: out.update(
        table=span_speed(study, scheduler=cluster.scheduler_address).table))
    client = distributed.Client(cluster.scheduler_address, set_as_default=False)
    try:
        thread.start()
        deadline = time.time() + 60
        while time.time() < deadline and not any(client.processing().values()):
            time.sleep(0.05)
        # the kill must land while units are running, or the retry is never exercised
        assert any(client.processing().values()), "no unit started on the cluster in 60 s"
        victim = next(iter(cluster.workers.values()))
        os.kill(victim.process.pid, signal.SIGKILL)
        thread.join(300)
    finally:
        client.close()
    assert "table" in out
    num = serial.select_dtypes("number").columns
    assert np.array_equal(serial[num].to_numpy(), out["table"][num].to_numpy())


def test_fe_design_points_on_a_cluster_equal_serial(cluster):
    """CCD design points of an update (FE modal analyses at 3 parameter points) on the
    cluster: frequencies and sensor shapes bit-identical to the serial runs."""
    from pathlib import Path

    from fe_update.model import load_model
    from fe_update.updating.forward import FEForward

    model = load_model(Path(__file__).resolve().parents[1] / "models" / "example_bridge.toml")
    keys = ("deck.E_Pa", "girder.E_Pa")
    sensors = np.array([[6.0, 0.0], [12.0, 2.4]])
    points = np.array([[2.4e10, 2.9e10], [2.8e10, 3.2e10], [2.0e10, 2.5e10]])
    serial = FEForward(model, keys, sensors, 3)(points)
    remote = FEForward(model, keys, sensors, 3, scheduler=cluster.scheduler_address)(points)
    for a, b in zip(serial, remote):
        assert np.array_equal(a, b)


@pytest.mark.slow
def test_identification_runs_on_a_cluster_equal_serial(cluster):
    """The runs of a workbook's identification (two runs of the example workbook, 150
    particles, no least-squares refinement) on the cluster: every identified mean, std and
    interval bit-identical to the serial runs (each run keeps its own seed), and so are the
    runs identified in two local worker processes (``update_model.py --jobs``)."""
    from dataclasses import replace
    from pathlib import Path

    from fe_update.identify.identification import IdentifyOptions
    from fe_update.identify.workbook_runs import identify_all_runs
    from fe_update.model import load_model
    from fe_update.vbi.bridge import fe_bridge
    from fe_update.workbook import read_workbook

    root = Path(__file__).resolve().parents[1]
    wb = read_workbook(root / "field_data" / "example_bridge.xlsx")
    wb = replace(wb, runs=wb.runs[:2])
    bridge = fe_bridge(load_model(root / "models" / "example_bridge.toml"), 20)
    options = IdentifyOptions(method="bootstrap", n_particles=150, refine=False)
    serial, none = identify_all_runs(wb, bridge, options, seed=3)
    remote, failed = identify_all_runs(wb, bridge, options, seed=3,
                                       scheduler=cluster.scheduler_address)
    local, failed_here = identify_all_runs(wb, bridge, options, seed=3, jobs=2)
    assert len(remote) == 2 and len(local) == 2 and not none and not failed and not failed_here
    for a, b, c in zip(serial, remote, local):
        for field in ("mean", "std", "ci95", "predicted_acc_m_s2"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), field
            assert np.array_equal(getattr(a, field), getattr(c, field)), field
