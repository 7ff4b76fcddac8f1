"""Pieces of a batch on the threads of the BLAS pool (fe_update/parallel.py: batch_pieces,
map_pieces, map_batch). Reference: counting, and the serial loop in this process."""

import threading

import numpy as np

from fe_update import parallel
from fe_update.identify.whole_record import RecordTarget
from fe_update.parallel import MIN_PIECE, batch_pieces, blas_threads, map_batch, map_pieces


def test_batch_pieces_cover_the_batch_in_order():
    """Reference: counting. Every member is in exactly one piece, in order; a pass of
    ``per_pass`` members is cut into at most ``threads`` pieces of at least MIN_PIECE."""
    for n, per_pass, threads in [(400, 400, 2), (400, 150, 4), (31, 31, 8), (1000, 1000, 3)]:
        pieces = batch_pieces(n, per_pass, threads)
        assert np.array_equal(np.concatenate([np.arange(p.start, p.stop) for p in pieces]),
                              np.arange(n))
        assert len(pieces) <= -(-n // per_pass) * threads
        assert min(p.stop - p.start for p in pieces) >= min(MIN_PIECE, per_pass, n)
    assert [p.stop for p in batch_pieces(400, 400, 2)] == [200, 400]
    assert [p.stop for p in batch_pieces(400, 150, 2)] == [75, 150, 225, 300, 350, 400]


def test_map_pieces_runs_on_threads_in_order_with_one_blas_thread_inside():
    """Reference: the serial loop. The results come in the pieces' order; with 3 threads
    the pieces run on more than one thread; inside the region the BLAS pool has one thread,
    so a nested batch stays serial."""
    seen, inner = set(), []

    def piece(sl):
        seen.add(threading.get_ident())
        inner.append(blas_threads())
        threading.Event().wait(0.05)  # long enough for the pool to start every thread
        return np.arange(sl.start, sl.stop) ** 2

    pieces = batch_pieces(300, 300, 3)
    out = map_pieces(piece, pieces, 3)
    assert [o[0] for o in out] == [p.start ** 2 for p in pieces]
    assert len(seen) > 1 and set(inner) == {1}
    assert np.array_equal(np.concatenate(map_pieces(piece, pieces, 1)), np.arange(300) ** 2)


def test_band_energy_on_threads_equals_one_piece(monkeypatch):
    """Reference: the same residuals' band energies and band likelihoods in one piece (to
    the last bit: every member's transform and sums are its own)."""
    rng = np.random.default_rng(4)
    tg = RecordTarget(None, None, rng.standard_normal((500, 3)), 100.0, 0.05, 5.0)
    r = rng.standard_normal((150, 500, 3))
    monkeypatch.setattr(parallel, "blas_threads", lambda: 1)
    one = tg.band_energy(r)
    ll_one = tg.band_log_lik(one)
    monkeypatch.setattr(parallel, "blas_threads", lambda: 4)
    assert len(batch_pieces(150, 150, 4)) == 4
    assert np.array_equal(tg.band_energy(r), one)
    assert np.array_equal(tg.band_log_lik(one), ll_one)
    assert np.array_equal(map_batch(lambda sl: r[sl, 0], 150), r[:, 0])
