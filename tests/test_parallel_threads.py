"""Pieces of a batch on the threads of the BLAS pool (fe_update/parallel.py: batch_pieces,
map_pieces, map_batch) and their users (the identification's forward model and band
likelihood). Reference: counting, and the same computation in one piece on one thread."""

import threading

import numpy as np
import pytest

from fe_update import parallel
from fe_update.identify.whole_record import RecordTarget
from fe_update.parallel import PIECE, batch_pieces, blas_threads, map_batch, map_pieces
from fe_update.vbi import build_road, iso8608_profiles, particles
from fe_update.vbi.particles import VehicleModes
from tests.identify.test_smc_vs_mcmc import small_case


def test_batch_pieces_cut_by_size_alone():
    """Reference: counting. Every member is in exactly one piece, in order; no pass holds
    more than ``per_pass`` members; pieces are within 1.5x of PIECE (or the whole pass)."""
    for n, per_pass in [(400, 400), (400, 150), (31, 31), (1125, 500), (1, 1)]:
        passes = batch_pieces(n, per_pass)
        flat = [p for ps in passes for p in ps]
        assert np.array_equal(np.concatenate([np.arange(p.start, p.stop) for p in flat]),
                              np.arange(n))
        assert all(ps[-1].stop - ps[0].start <= per_pass for ps in passes)
        for ps in passes:
            size = ps[-1].stop - ps[0].start
            assert all(p.stop - p.start <= 1.5 * PIECE or len(ps) == 1 for p in ps), size
    assert [p.stop for p in batch_pieces(400, 400)[0]] == [100, 200, 300, 400]
    assert [len(ps) for ps in batch_pieces(1125, 500)] == [5, 5, 1]


def test_map_pieces_runs_on_threads_in_order_with_one_blas_thread_inside():
    """Reference: the serial loop. The results come in the pieces' order; with 3 threads
    the pieces run on more than one thread; inside the region the BLAS pool has one thread,
    so a nested batch stays serial; a piece's exception reaches the caller."""
    seen, inner = set(), []

    def piece(sl):
        seen.add(threading.get_ident())
        inner.append(blas_threads())
        threading.Event().wait(0.05)  # long enough for the pool to start every thread
        return np.arange(sl.start, sl.stop) ** 2

    pieces = batch_pieces(300, 300)[0]
    out = map_pieces(piece, pieces, 3)
    assert [o[0] for o in out] == [p.start ** 2 for p in pieces]
    assert len(seen) > 1 and set(inner) == {1}
    assert np.array_equal(np.concatenate(map_pieces(piece, pieces, 1)), np.arange(300) ** 2)

    def failing(sl):
        if sl.start > 0:
            raise ValueError(f"piece {sl.start}")
        return np.zeros(1)

    with pytest.raises(ValueError, match="piece 100"):
        map_pieces(failing, pieces, 3)


def test_map_batch_keeps_one_pass_in_memory_and_takes_an_empty_batch(monkeypatch):
    """Reference: counting. With passes of 150, no more than 150 members are being worked
    on at once on 4 threads; an empty batch gives fn's empty answer."""
    monkeypatch.setattr(parallel, "blas_threads", lambda: 4)
    lock, busy, most = threading.Lock(), [0], [0]

    def piece(sl):
        with lock:
            busy[0] += sl.stop - sl.start
            most[0] = max(most[0], busy[0])
        threading.Event().wait(0.02)
        with lock:
            busy[0] -= sl.stop - sl.start
        return np.arange(sl.start, sl.stop)

    assert np.array_equal(map_batch(piece, 700, 150), np.arange(700))
    assert 100 < most[0] <= 150
    assert map_batch(lambda sl: np.zeros((sl.stop - sl.start, 3)), 0).shape == (0, 3)


def test_band_energy_on_threads_equals_one_thread(monkeypatch):
    """Reference: the same residuals' band energies and band likelihoods on one thread (to
    the last bit: every member's transform and sums are its own)."""
    rng = np.random.default_rng(4)
    tg = RecordTarget(None, None, rng.standard_normal((500, 3)), 100.0, 0.05, 5.0)
    r = rng.standard_normal((250, 500, 3))
    monkeypatch.setattr(parallel, "blas_threads", lambda: 1)
    one = tg.band_energy(r)
    ll_one = tg.band_log_lik(one)
    monkeypatch.setattr(parallel, "blas_threads", lambda: 3)
    assert np.array_equal(tg.band_energy(r), one)
    assert np.array_equal(tg.band_log_lik(one), ll_one)


def _forward_on_threads(monkeypatch, forward, theta, threads):
    monkeypatch.setattr(parallel, "blas_threads", lambda: threads)
    return forward(theta)


def test_forward_on_threads_equals_one_thread_with_roads_and_a_fallen_back_piece(
        monkeypatch):
    """Reference: the identification's forward model on one thread. 260 parameter sets (3
    pieces) on 1 and 3 threads: equal to the last bit, on the passage's road, with one road
    per parameter set (``on_roads``), and when one vehicle's modal coordinates count as
    ill-conditioned, so that its piece falls back to the step loop."""
    target = small_case()
    forward = target.forward
    theta = target.priors.sample(260, np.random.default_rng(5))
    one = _forward_on_threads(monkeypatch, forward, theta, 1)
    assert np.array_equal(_forward_on_threads(monkeypatch, forward, theta, 3), one)

    x = np.arange(-20.0, 40.0, 0.05)
    rough = iso8608_profiles(x, "B", np.random.default_rng(6), 260, band=(0.05, 2.0))
    on_roads = forward.on_roads(build_road(x, None, rough, None, 260))
    roads_one = _forward_on_threads(monkeypatch, on_roads, theta, 1)
    assert np.array_equal(_forward_on_threads(monkeypatch, on_roads, theta, 3), roads_one)
    assert not np.allclose(roads_one, one)  # the roads did reach the prediction

    system = forward.stepper.with_vehicle(forward.space.vehicles(theta)).system
    cond = np.sort(VehicleModes.of(system).condition)
    monkeypatch.setattr(particles, "_MAX_CONDITION", 0.5 * (cond[-1] + cond[-2]))
    fallen = _forward_on_threads(monkeypatch, forward, theta, 1)
    assert np.array_equal(_forward_on_threads(monkeypatch, forward, theta, 3), fallen)
    assert not np.array_equal(fallen, one)  # one piece did fall back (round-off apart)
    np.testing.assert_allclose(fallen, one, rtol=0, atol=1e-9 * np.abs(one).max())
