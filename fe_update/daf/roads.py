"""The road samples of a DAF study: common random numbers on one master grid, in chunks.

A sample is a function of the chainage (bridge entrance at x = 0), drawn once for the whole
study on a master grid that covers every cell (the longest span, the longest vehicle and the
run-up), as an ISO 8608 class-A profile with random phases (:func:`fe_update.vbi.profile.
iso8608_profiles`). A cell takes its window of the master grid and scales it to its roughness
class: the spectral amplitudes go with sqrt(Gd(n0)), so a class k steps above A is the same
realisation times 2^k (Gd(n0) = 16e-6 4^k m^3). With ``pairing = "common"`` (the default)
every cell of a grid therefore sees the same samples, and the difference between two cells
carries no road noise of its own (common random numbers, e.g. Glasserman 2004, sec. 4.2);
``pairing = "independent"`` gives every cell its own samples (a bank per cell).

Samples are generated in chunks of :data:`GENERATION_CHUNK`, chunk c from the child seed
``SeedSequence(seed).spawn``-key ``(c,)``: sample i is always the same whatever the order in
which cells or chunks run (serial, worker processes or a Dask cluster), and a cell can stream
its samples chunk by chunk without holding them all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fe_update.errors import InputError
from fe_update.scenario.build import mean_profile, road_grid
from fe_update.scenario.specs import RoadSpec
from fe_update.vbi import profile as prof

#: samples per generation chunk (the unit of the child seeds)
GENERATION_CHUNK = 64
#: roughness classes, A first: the amplitude factor of class k is 2^k
CLASSES = "ABCDEFGH"


def class_factor(road_class: str) -> float:
    """Amplitude of an ISO 8608 class relative to class A: sqrt(Gd(n0) / Gd_A(n0)) = 2^k."""
    return 2.0 ** CLASSES.index(str(road_class).upper())


@dataclass(frozen=True)
class RoadBank:
    """The study's class-A road samples on the master grid x (n_x,) m (entrance at 0).

    seed : the bank's SeedSequence; band (n_min, n_max) cycles/m; independent_tracks: the
    right track has its own phases (else it equals the left).
    """

    seed: np.random.SeedSequence
    x: np.ndarray
    band: tuple[float, float]
    independent_tracks: bool

    @property
    def dx(self) -> float:
        return float(self.x[1] - self.x[0])

    def _chunk(self, c: int):
        child = np.random.SeedSequence(self.seed.entropy, spawn_key=self.seed.spawn_key + (c,))
        rng = np.random.default_rng(child)
        left = prof.iso8608_profiles(self.x, "A", rng, GENERATION_CHUNK, self.band)
        right = (prof.iso8608_profiles(self.x, "A", rng, GENERATION_CHUNK, self.band)
                 if self.independent_tracks else None)
        return left, right

    def tracks(self, start: int, stop: int, window: slice):
        """Class-A left and right (None: same as left) elevations (stop - start, n_window) m
        of samples start..stop-1 on the master-grid window."""
        lefts, rights = [], []
        for c in range(start // GENERATION_CHUNK, (stop - 1) // GENERATION_CHUNK + 1):
            lo = max(start - c * GENERATION_CHUNK, 0)
            hi = min(stop - c * GENERATION_CHUNK, GENERATION_CHUNK)
            left, right = self._chunk(c)
            lefts.append(left[lo:hi, window])
            if right is not None:
                rights.append(right[lo:hi, window])
        return np.concatenate(lefts), (np.concatenate(rights) if rights else None)


def master_grid(road: RoadSpec, length_m: float, vehicle_length_m: float) -> np.ndarray:
    """The grid (n_x,) m covering a bridge of length_m (the longest of the study) and a
    vehicle vehicle_length_m long (the longest), with the road's run-up."""
    return road_grid(road, length_m, vehicle_length_m)


def road_bank(road: RoadSpec, seed: np.random.SeedSequence, length_m: float,
              vehicle_length_m: float) -> RoadBank:
    return RoadBank(seed, master_grid(road, length_m, vehicle_length_m),
                    tuple(road.band_cycles_m), road.tracks == "independent")


def cell_road(bank: RoadBank | None, road: RoadSpec, length_m: float, spans_m,
              vehicle_length_m: float, samples: range, direction: int = 1) -> prof.RoadProfile:
    """The road of samples ``samples`` (a range) of a cell: the bank's realisations on the
    cell's window scaled to the road's class, plus the mean profile (camber, settlement,
    bumps), tyre-patch smoothed. A smooth road (bank None) has one (zero) sample."""
    x = road_grid(road, length_m, vehicle_length_m)
    mean = mean_profile(road, x, spans_m, length_m, direction)
    if bank is None or not road.rough:
        return prof.build_road(x, mean, None, None, 1, road.contact_length_m)
    i0 = round((x[0] - bank.x[0]) / bank.dx)
    if i0 < 0 or i0 + x.size > bank.x.size or abs(bank.dx - (x[1] - x[0])) > 1e-12 * bank.dx:
        raise InputError(f"road: a cell's road ({x[0]:g} .. {x[-1]:g} m) lies outside the "
                         f"study's sample grid ({bank.x[0]:g} .. {bank.x[-1]:g} m)")
    left, right = bank.tracks(samples.start, samples.stop, slice(i0, i0 + x.size))
    scale = class_factor(road.class_)
    right = None if right is None else scale * right
    return prof.build_road(x, mean, scale * left, right, len(samples), road.contact_length_m)
