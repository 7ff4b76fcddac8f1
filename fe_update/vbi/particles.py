"""Sensor accelerations of a large batch of DIFFERENT vehicles (particles) over one passage.

The step loop spends its time in many small numpy operations on (n_batch, n_modes) arrays at
every step. Here the coupled Newmark recursion is split at the tyres into two subsystems that
only share the n_wheels contact forces, and each is advanced the way that suits it. The
discrete equations are the step loop's, so the results agree with it to round-off (measured
3e-13 to 4e-11 of the largest acceleration, tests/vbi/test_particles.py and
benchmarks/vbi_particle_batch.py).

- The bridge (common to the batch; per mode a time-invariant Newmark map ``A_m``, 3x3 on
  (q, q', q''), with the eigenvalues lam, conj(lam), 0) is advanced in BLOCKS of time steps
  by level-3 BLAS products: from the complex modal coordinate ``xi = left . x`` at the
  block's start and the block's wheel forces to the deflections under the wheels, the station
  accelerations and the next block's coordinates (kernels ``2 Re(right lam^l xi)`` and the
  Markov parameters ``A_m^l b_m``, built once per block). Inside a block, only the
  deflection under the wheels (n_wheels, n_batch) is formed per step.
- Each vehicle WITH its tyres (driven by the deck-minus-road displacement under its wheels, so
  it has no rigid-body mode) is advanced in its own modal coordinates: Newmark average
  acceleration is the trapezoidal rule on the first-order form ``z' = A_c z + B_c g``
  (z = (v, v'); Hughes 1987, ch. 9), so with ``A_c = X diag(s) X^-1`` each coordinate obeys
  ``zeta_{k+1} = mu zeta_k + beta (g_k + g_{k+1})``, ``mu = (1 + h s)/(1 - h s)``, h = dt/2,
  kept as real 2x2 blocks (a complex pair, or two real multipliers of overdamped modes).
- Per step and member, the contact forces solve the step loop's symmetric positive definite
  capacitance system (n_wheels unknowns: tyre and suspension compliance plus the deck's
  ``phi D^-1 phi^T``). This per-level recursion is compiled with numba (:func:`_wheel_forces`):
  it is sequential in time and holds a few values per member, so as numpy calls it would
  cost their overhead, not their arithmetic.

- The members are advanced in contiguous pieces of about 100 (:func:`fe_update.parallel.
  batch_pieces`), side by side on the threads of the process's BLAS pool
  (:func:`fe_update.parallel.blas_threads`: every core by default, one in a worker
  process): each piece's block products run on one BLAS thread and the compiled recursion
  releases the GIL, so the threads share nothing but the block kernels (a cached block is
  built once, under a lock). The cut depends on the batch size alone, and no member's
  arithmetic depends on the others, so the numbers do not depend on the threads.

Arrays of the block loop have the batch axis LAST (contiguous rows of n_batch values, the
fast layout of the block products); the result is returned batch first. Cost per
step and member: about 100 flops in the compiled recursion; per block a few products of
(., 2 n_modes) or (., block n_wheels) by n_batch columns. Limits: tyre dampers (c_c != 0) and
vehicles without DOFs use the step loop, and so does a batch with a (nearly) defective vehicle
(critically damped: eigenvector condition number above 1e8), whose modal coordinates would
amplify round-off.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numba
import numpy as np

from fe_update.parallel import map_passes
from fe_update.vbi.integrators import Integrator, Recording, StepLoop
from fe_update.vbi.system import GAMMA, CoupledSystem

BLOCK = 32  # Newmark steps per block of bridge kernels (24-48 cost the same)
_MAX_CONDITION = 1e8
#: bytes of block kernels kept per passage and set of output levels (the rest is rebuilt per
#: call)
CACHE_BYTES = 256 * 2**20
_CACHE_LOCK = threading.Lock()


@dataclass(frozen=True)
class BridgeKernels:
    """Per-mode Newmark map of the bridge, common to the batch.

    A (n_modes, 3, 3) on the state (q, q', q'') and b (n_modes, 3), the response to a unit
    modal force at the new level (the step loop's recursion); Ab_pow (L + 1, n_modes, 3) the
    Markov parameters A^l b. A has the eigenvalues lam, conj(lam) and 0 (the acceleration is
    fixed by equilibrium), so for l >= 1 ``A^l x = 2 Re(right lam^l (left . x))``: a block
    starts from the complex modal coordinate xi = left . x (n_modes,) alone. right, left
    (n_modes, 3) complex with left . right = 1; lb = left . b."""

    A: np.ndarray
    b: np.ndarray
    Ab_pow: np.ndarray
    lam: np.ndarray
    right: np.ndarray
    left: np.ndarray
    lb: np.ndarray

    @classmethod
    def of(cls, system: CoupledSystem, L: int) -> BridgeKernels:
        c, mb = system.newmark, system.modal
        D = mb.D
        row_q = np.stack([c.a0 + c.a1 * mb.cb, c.a2 + c.a4 * mb.cb, c.a3 + c.a5 * mb.cb], 1)
        row_q = row_q / D[:, None]
        row_dd = c.a0 * row_q - np.array([c.a0, c.a2, c.a3])
        row_d = c.dt * GAMMA * row_dd + np.array([0.0, 1.0, c.dt * (1 - GAMMA)])
        A = np.stack([row_q, row_d, row_dd], axis=1)
        b = np.stack([1.0 / D, c.dt * GAMMA * c.a0 / D, c.a0 / D], axis=1)
        Ab_pow = np.empty((L + 1,) + b.shape)
        Ab_pow[0] = b
        for lag in range(1, L + 1):
            Ab_pow[lag] = np.einsum("mij,mj->mi", A, Ab_pow[lag - 1])
        w, V = np.linalg.eig(A)
        pick = np.argmax(w.imag, axis=1)
        rows = np.arange(A.shape[0])
        left = np.linalg.inv(V)[rows, pick]
        return cls(A, b, Ab_pow, w[rows, pick], V[rows, :, pick], left,
                   np.einsum("mi,mi->m", left, b))


def _pair_blocks(s: np.ndarray):
    """Per member, the nv real 2x2 blocks of 2 nv eigenvalues s (n_b, 2 nv) of a real
    matrix: each complex pair (its member with Im > 0) is one block, the real eigenvalues
    are taken two by two. Returns the eigenvalue indices of each block's two components
    first, second (n_b, nv) and is_complex (n_b, nv)."""
    n2 = s.shape[1]
    key = np.where(s.imag > 0, 0, np.where(s.imag == 0, 1, 2))
    order = np.argsort(key, axis=1, kind="stable")
    n_c = np.sum(s.imag > 0, axis=1)[:, None]
    q = np.arange(n2 // 2)[None]
    cplx = q < n_c
    pos_first = np.where(cplx, q, n_c + 2 * (q - n_c))
    pos_second = np.where(cplx, q, pos_first + 1)
    return (np.take_along_axis(order, pos_first, 1), np.take_along_axis(order, pos_second, 1),
            cplx)


@dataclass(frozen=True)
class VehicleModes:
    """Modal coordinates of the vehicles with their tyres (module docstring) as real 2x2
    blocks, members LAST: a complex pair of multipliers mu = a +- ib is the block (Re zeta,
    Im zeta) -> [[a, -b], [b, a]], two real multipliers the diagonal block of their
    coordinates.

    R (2, 2, nv, n_b) the block maps; B2 (2, nv, n_wheels, n_b) the input of the wheel forces
    g = k (y - r) of both levels of a step, (1 + mu) beta; rows (n_wheels, 2, nv, n_b) the
    rows giving Rinv k A v from the blocks, with Rinv (n_wheels, n_wheels, n_b) = k^-1 +
    A V^-1 A^T the vehicles' instantaneous compliance at the wheels (tyre and suspension);
    RinvP = Rinv P (n_wheels, n_b); mu, beta, Xinv the complex eigen quantities (members
    first) for the initial state; first, second, is_complex the blocks' eigenvalues
    (:func:`_pair_blocks`); condition (n_b,) of the eigenvector matrix."""

    R: np.ndarray
    B2: np.ndarray
    rows: np.ndarray
    Rinv: np.ndarray
    RinvP: np.ndarray
    mu: np.ndarray
    beta: np.ndarray
    Xinv: np.ndarray
    first: np.ndarray
    second: np.ndarray
    is_complex: np.ndarray
    condition: np.ndarray

    @classmethod
    def of(cls, system: CoupledSystem) -> VehicleModes:
        veh, h, wh = system.vehicle, system.newmark.h, system.wheels
        nb, nv, nw = veh.n_batch, veh.n_dof, veh.n_wheels
        A, k = veh.contact_dof, veh.contact_k_N_m
        Minv = np.linalg.inv(veh.M)
        Kt = veh.K + np.einsum("bw,wi,wj->bij", k, A, A)
        Ac = np.zeros((nb, 2 * nv, 2 * nv))
        Ac[:, :nv, nv:] = np.eye(nv)
        Ac[:, nv:, :nv] = -Minv @ Kt
        Ac[:, nv:, nv:] = -Minv @ veh.C
        Bc = np.zeros((nb, 2 * nv, nw))
        Bc[:, nv:] = Minv @ A.T
        s, X = np.linalg.eig(Ac)
        Xinv = np.linalg.inv(X)
        mu = (1 + h * s) / (1 - h * s)
        beta = h * (Xinv @ Bc) / (1 - h * s)[..., None]
        Rinv = wh.AVA + np.einsum("bw,wv->bwv", wh.Ginv, np.eye(nw))
        E = (Rinv * k[:, None, :]) @ (A @ X[:, :nv])  # (n_b, nw, 2 nv): Rinv k A v = Re(E zeta)
        first, second, cplx = _pair_blocks(s)
        R, B2, rows = _block_parts(mu, (1 + mu)[..., None] * beta, E, first, second, cplx)
        return cls(R, B2, rows, np.ascontiguousarray(Rinv.transpose(1, 2, 0)),
                   np.einsum("bij,bj->ib", Rinv, wh.static_load_N), mu, beta, Xinv, first,
                   second, cplx, np.linalg.cond(X))

    def blocks_of(self, zeta: np.ndarray) -> np.ndarray:
        """(2, nv, n_b) block coordinates of complex modal coordinates zeta (n_b, 2 nv)."""
        z1 = np.take_along_axis(zeta, self.first, 1)
        z2 = np.take_along_axis(zeta, self.second, 1)
        p1 = np.where(self.is_complex, z1.imag, z2.real)
        return np.ascontiguousarray(np.stack([z1.real, p1]).transpose(0, 2, 1))


def _block_parts(mu, beta2, E, first, second, cplx):
    """R (2, 2, nv, n_b), B2 (2, nv, nw, n_b), rows (nw, 2, nv, n_b) of the real blocks
    (:class:`VehicleModes`): a complex block's coordinates are (Re zeta, Im zeta) and its
    output 2 Re(E zeta) (the conjugate coordinate gives the other half)."""
    m1, m2 = np.take_along_axis(mu, first, 1), np.take_along_axis(mu, second, 1)
    R = np.where(cplx, np.stack([np.stack([m1.real, -m1.imag]), np.stack([m1.imag, m1.real])]),
                 np.stack([np.stack([m1.real, 0 * m1.real]), np.stack([0 * m2.real, m2.real])]))
    b1 = np.take_along_axis(beta2, first[..., None], 1)
    b2 = np.take_along_axis(beta2, second[..., None], 1)
    c3 = cplx[..., None]
    B2 = np.stack([b1.real, np.where(c3, b1.imag, b2.real)])  # (2, n_b, nv, nw)
    e1 = np.take_along_axis(E, first[:, None], 2)
    e2 = np.take_along_axis(E, second[:, None], 2)
    c2 = cplx[:, None]
    rows = np.stack([np.where(c2, 2 * e1.real, e1.real),
                     np.where(c2, -2 * e1.imag, e2.real)])  # (2, n_b, nw, nv)
    return (np.ascontiguousarray(R.transpose(0, 1, 3, 2)),
            np.ascontiguousarray(B2.transpose(0, 2, 3, 1)),
            np.ascontiguousarray(rows.transpose(2, 0, 3, 1)))


def _block_bridge(kern: BridgeKernels, phi: np.ndarray, ps: np.ndarray, out_levels):
    """Common kernels of one block of L levels (phi (L, n_wheels, n_modes) under the wheels;
    out_levels: block positions 1..L of the output levels; ps (n_st, n_modes) stations).

    Returns G (L n_wheels + n_out n_st, 2 n_modes): from the block's initial coordinates
    (Re xi, Im xi) to the free deflections under the wheels at every level, then to the free
    station accelerations at the output levels; H (L, n_wheels, L n_wheels): block l holds
    the deflection at level l per unit wheel force at the earlier levels of the block
    (columns of levels >= l are zero); M (2 n_modes + n_out n_st, L n_wheels): from the
    block's wheel forces to the coordinates (Re xi, Im xi) at its end and to the station
    accelerations; lam^L (n_modes,) complex."""
    L, nw, nm = phi.shape
    lags = np.arange(1, L + 1)
    o = np.asarray(out_levels, int)
    powers = kern.lam[None] ** np.arange(L + 1)[:, None]  # (L + 1, n_modes)
    kq = 2 * kern.right[:, 0] * powers[lags]  # (L, nm): q at lag l per unit xi
    kdd = 2 * kern.right[:, 2] * powers[o]  # (n_out, nm)

    def real_cols(z):  # Re(z xi) = Re z Re xi - Im z Im xi
        return np.concatenate([z.real, -z.imag], axis=-1)

    G = np.concatenate([real_cols(kq[:, None] * phi).reshape(L * nw, 2 * nm),
                        real_cols(kdd[:, None] * ps[None]).reshape(-1, 2 * nm)])
    diff = lags[:, None] - lags[None, :]  # l - j
    hq = np.where((diff > 0)[..., None], kern.Ab_pow[np.clip(diff, 0, L), :, 0], 0.0)
    H = np.einsum("lwm,ljm,jvm->lwjv", phi, hq, phi).reshape(L, nw, L * nw)
    to_end = powers[L - lags] * kern.lb  # (L, nm): xi at the block end per unit modal force
    M_xi = np.einsum("jm,jwm->mjw", to_end, phi).reshape(nm, L * nw)
    d_o = o[:, None] - lags[None, :]  # l_out - j
    hdd = np.where((d_o >= 0)[..., None], kern.Ab_pow[np.clip(d_o, 0, L), :, 2], 0.0)
    H_acc = np.einsum("jwm,ojm,sm->osjw", phi, hdd, ps).reshape(-1, L * nw)
    M = np.concatenate([M_xi.real, M_xi.imag, H_acc])
    return G, H, M, powers[L]


@dataclass
class BlockKernels:
    """The bridge's kernels of every block of one passage (:func:`_block_bridge`), common to
    every batch of vehicles over it: they depend on the modes, the time step and the wheel
    positions, not on the vehicle parameters. Built on first use and kept in the system's
    modal block (``ModalBlock.cache``), up to :data:`CACHE_BYTES` per set of output levels,
    for the passage whose deck and station ordinates they were built from (another passage
    rebuilds them), so that the many batches of an identification over one passage build
    them once. ``blocks``: first level k0 -> kernels; ``nbytes``: their size."""

    kern: BridgeKernels
    phi: np.ndarray
    station_phi: np.ndarray
    blocks: dict = field(default_factory=dict)
    nbytes: int = 0
    full: bool = False
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    @classmethod
    def of(cls, system: CoupledSystem, levels: np.ndarray) -> BlockKernels:
        """The cached kernels of ``system``'s passage for the output ``levels``."""
        key = ("particle-blocks", BLOCK, levels.size, int(levels[0]) if levels.size else 0,
               int(levels[1] - levels[0]) if levels.size > 1 else 0)
        p, cache = system.passage, system.modal.cache
        with _CACHE_LOCK:  # batches of one passage may start side by side (map_pieces)
            entry = cache.get(key)
            if entry is None or entry.phi is not p.phi or entry.station_phi is not p.station_phi:
                # another passage on this modal block (not done by with_vehicle / take): rebuild
                entry = cache[key] = cls(BridgeKernels.of(system, BLOCK), p.phi, p.station_phi)
        return entry

    def at(self, k0: int, ks: np.ndarray, out_levels: np.ndarray):
        """The kernels of the block of levels ks (after level k0). The member pieces of one
        batch ask for the same block at about the same time: while the cache has room, one
        builds it and the others wait for it (the lock), so a cached block is built once;
        once it is full, each piece builds the blocks it needs without waiting."""
        parts = self.blocks.get(k0)
        if parts is not None:
            return parts
        if self.full:
            return _block_bridge(self.kern, self.phi[ks], self.station_phi, out_levels)
        with self.lock:
            parts = self.blocks.get(k0)
            if parts is not None:
                return parts
            parts = _block_bridge(self.kern, self.phi[ks], self.station_phi, out_levels)
            size = sum(a.nbytes for a in parts)
            if self.nbytes + size <= CACHE_BYTES:
                self.blocks[k0] = parts
                self.nbytes += size
            else:
                self.full = True
        return parts

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["lock"]  # a lock cannot be pickled or copied; each copy gets its own
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.lock = threading.Lock()


class ParticleBatch(Integrator):
    """Station accelerations of a batch of different vehicles (module docstring). The full
    whole-passage response (:meth:`record`) is the step loop's."""

    def record(self, recording: Recording) -> dict:
        return StepLoop(self.system).record(recording)

    def fast_path(self) -> bool:
        """True when the split formulation applies (module docstring, limits)."""
        veh = self.system.vehicle
        return veh.n_dof > 0 and not np.any(veh.contact_c_Ns_m)

    def accelerations(self, every: int = 1, members: int | None = None, first: int = 0
                      ) -> np.ndarray:
        """(n_batch, n_levels, n_stations) m/s2, down +, at the levels first, first + every,
        ... (n_levels = (n_steps - 1 - first) // every + 1), batch first (a transposed view
        of the block loop's array); members: batch members per pass (default all).

        The members are cut into pieces of about 100 (:func:`fe_update.parallel.
        batch_pieces`), advanced side by side on the threads of the BLAS pool (the block
        products run one BLAS thread each and the compiled recursion releases the GIL);
        a batch with an ill-conditioned vehicle falls back to the step loop as a whole. The
        numbers do not depend on the threads."""
        s = self.system
        levels = np.arange(int(first), s.passage.n_steps, int(every))
        if not self.fast_path():
            return self._by_steps(levels)
        blocks = BlockKernels.of(s, levels)
        acc = np.empty((levels.size, s.passage.station_phi.shape[0], s.n_batch))
        done = map_passes(lambda c: self._run(blocks, c, levels, acc), s.n_batch, members)
        if not all(done):
            return self._by_steps(levels)
        return acc.transpose(2, 0, 1)  # members first (a view: no copy of the record)

    def _by_steps(self, levels: np.ndarray) -> np.ndarray:
        acc = StepLoop(self.system).simulate(record_vehicle=False).acc_m_s2
        return acc[:, levels]

    def _run(self, blocks: BlockKernels, cols: slice, levels: np.ndarray, acc: np.ndarray
             ) -> bool:
        """Accelerations of the members ``cols`` by the block loop into acc[:, :, cols]
        (n_levels, n_st, n_batch); False when a vehicle's modal coordinates are
        ill-conditioned."""
        idx = np.arange(cols.start, cols.stop)
        s = self.system.take(idx) if idx.size != self.system.n_batch else self.system
        p = s.passage
        modes = VehicleModes.of(s)
        if not np.all(modes.condition < _MAX_CONDITION):
            return False
        state = _initial(s, modes, blocks.kern)
        out = acc[:, :, cols]
        out[levels == 0] = 0.0  # static equilibrium: q'' = 0
        k = np.ascontiguousarray(s.wheels.k_c.T)
        road = np.ascontiguousarray(np.moveaxis(p.road_r, 0, -1))  # (n_steps, nw, n_road)
        start = _run_up_levels(p.phi, state["xi"])
        if start:
            _vehicles_alone(state, modes, k, road[1 : start + 1])
            out[slice(*np.searchsorted(levels, [1, start + 1]))] = 0.0  # bridge at rest
        for k0 in range(start, p.n_steps - 1, BLOCK):
            ks = np.arange(k0 + 1, min(k0 + 1 + BLOCK, p.n_steps))
            want = slice(*np.searchsorted(levels, [ks[0], ks[-1] + 1]))  # levels ascend
            out[want] = _advance(state, modes, blocks.at(k0, ks, levels[want] - k0),
                                 s.modal.S_deck[ks], k, road[ks], acc.shape[1])
        return True


def _initial(system: CoupledSystem, modes: VehicleModes, kern: BridgeKernels) -> dict:
    """Block-loop state at level 0 (static equilibrium), members last: the bridge's modal
    coordinates xi (2, n_modes, n_b) (re, im) and the vehicles' block coordinates (2, nv,
    n_b) of zeta_hat, the part of the next level's coordinates known before its wheel
    input."""
    s0 = system.initial_state()
    x = np.stack([s0.q, s0.dq, s0.ddq], axis=1)  # (nb, 3, nm)
    xi = np.einsum("mi,bim->mb", kern.left, x)
    zeta = np.einsum("bij,bj->bi", modes.Xinv, np.concatenate([s0.v, s0.dv], axis=1))
    y0 = s0.q @ system.passage.phi[0].T
    g0 = system.vehicle.contact_k_N_m * (y0 - system.passage.road_r[:, 0])
    zh = modes.mu * zeta + np.einsum("biw,bw->bi", modes.beta, g0)
    return {"xi": np.stack([xi.real, xi.imag]), "blocks": modes.blocks_of(zh)}


def _run_up_levels(phi: np.ndarray, xi: np.ndarray) -> int:
    """The last level R of the run-up: levels 0..R have every wheel off the deck (phi = 0,
    n_steps x n_wheels x n_modes) and the bridge starts at rest (xi = 0); 0 when none."""
    if np.any(xi):
        return 0
    on = np.any(phi != 0, axis=(1, 2))
    if on[0]:
        return 0
    return int(np.argmax(on)) - 1 if on.any() else phi.shape[0] - 1


def _vehicles_alone(state: dict, modes: VehicleModes, k, r, chunk: int = 128) -> None:
    """Advance the vehicles over run-up levels (r (R, nw, n_road) road under the wheels).

    With no wheel on the deck (phi = 0, S = 0, H = 0) :func:`_advance` reduces to the
    vehicles' own recurrence P <- R P + B2 g with g = -k r, and the contact forces feed
    nothing back (their columns of M vanish with phi); no output is wanted there. So the
    state after a chunk of L levels is formed at once, P_L = R^L P_0 + sum_s R^(L-1-s)
    B2 g_s, from the block powers R^0..R^chunk (|mu| <= 1: a damped vehicle's powers stay
    bounded)."""
    P = state["blocks"]
    steps = min(chunk, r.shape[0])
    powers = np.empty((steps + 1,) + modes.R.shape)  # (steps + 1, 2, 2, nv, n_b)
    powers[0] = np.eye(2)[:, :, None, None]
    for t in range(steps):
        powers[t + 1] = np.einsum("cdib,deib->ceib", modes.R, powers[t])
    for c0 in range(0, r.shape[0], steps):
        g = -k[None] * r[c0 : c0 + steps]  # (L, nw, n_b)
        inputs = np.einsum("ciwb,lwb->lcib", modes.B2, g)
        n = inputs.shape[0]
        P = (np.einsum("cdib,dib->cib", powers[n], P)
             + np.einsum("lcdib,ldib->cib", powers[n - 1 :: -1], inputs))
    state["blocks"] = P


def _advance(state: dict, modes: VehicleModes, bridge, S, k, r, n_st: int) -> np.ndarray:
    """Advance the state over one block of L = len(S) levels, members last: S (L, nw, nw)
    deck compliance under the wheels, k (nw, n_b) tyre stiffness, r (L, nw, n_road) road
    under the wheels. Per level: the vehicles' predicted Rinv k A v (tyre input of the level
    not yet applied) and the deck's predicted deflection d under the wheels give the contact
    forces by (Rinv + S) f = Rinv (P + k A v) - u, u = d - r; then the wheel inputs
    g = k (u + S f) move the vehicles' coordinates (:func:`_wheel_forces`). Returns the
    station accelerations of the block's output levels (n_out, n_st, n_b)."""
    G, H, M, lam_L = bridge
    xi, P = state["xi"], state["blocks"]
    nm, nb = xi.shape[1:]
    L, nw = S.shape[0], S.shape[-1]
    free = G @ xi.reshape(2 * nm, nb)
    F = np.empty((L * nw, nb))
    _wheel_forces(free[: L * nw].reshape(L, nw, nb), r, H, S, modes.rows, P, modes.RinvP,
                  modes.Rinv, k, modes.R, modes.B2, F)
    out = M @ F
    xc = (xi[0] + 1j * xi[1]) * lam_L[:, None] + (out[:nm] + 1j * out[nm : 2 * nm])
    state["xi"] = np.stack([xc.real, xc.imag])
    return (free[L * nw :] + out[2 * nm :]).reshape(-1, n_st, nb)


@numba.njit(cache=True, nogil=True)
def _wheel_forces(d_free, r, H, S, rows, P, RinvP, Rinv, k, R, B2, F):  # pragma: no cover
    """The per-level recursion of one block (:func:`_advance`): contact forces F (L nw,
    n_b) into F, the vehicles' block coordinates P (2, nv, n_b) advanced in place. Compiled
    (numba): the recursion is sequential in time and its arrays hold a few values per
    member, so as numpy calls it costs their overhead (about 15 calls of ~2 us per level),
    not their arithmetic (about 100 flops per member and level). Every inner loop runs over
    the members (contiguous, so that it vectorises). The contact system (Rinv + S_j) f = v
    is solved by Gaussian elimination without pivoting (its matrix is symmetric positive
    definite: the pivots are those of Cholesky)."""
    L, nw, nb = d_free.shape
    nv = P.shape[1]
    road = r.shape[2] > 1
    u, v, f = np.empty((nw, nb)), np.empty((nw, nb)), np.empty((nw, nb))
    A = np.empty((nw, nw, nb))
    m = np.empty(nb)
    for j in range(L):
        for w in range(nw):
            for b in range(nb):
                u[w, b] = d_free[j, w, b] - r[j, w, b if road else 0]
            for q in range(j * nw):  # deflection from the block's earlier wheel forces
                h = H[j, w, q]
                for b in range(nb):
                    u[w, b] += h * F[q, b]
            for b in range(nb):
                v[w, b] = RinvP[w, b] - u[w, b]
            for c in range(2):
                for i in range(nv):
                    for b in range(nb):
                        v[w, b] += rows[w, c, i, b] * P[c, i, b]
            for x in range(nw):
                s_wx = S[j, w, x]
                for b in range(nb):
                    A[w, x, b] = Rinv[w, x, b] + s_wx
        _solve_contact(A, v, f, m)
        for w in range(nw):  # wheel inputs g = k (u + S f), kept in u
            for x in range(nw):
                s_wx = S[j, w, x]
                for b in range(nb):
                    u[w, b] += s_wx * f[x, b]
            for b in range(nb):
                F[j * nw + w, b] = f[w, b]
                u[w, b] *= k[w, b]
        _advance_vehicles(P, R, B2, u)


@numba.njit(cache=True, nogil=True)
def _solve_contact(A, v, f, m):  # pragma: no cover
    """f with A f = v for a stack of SPD systems A (nw, nw, n_b) (A and v are overwritten;
    m (n_b,) scratch): Gaussian elimination without pivoting, members innermost."""
    nw, nb = v.shape
    for p in range(nw):
        for i in range(p + 1, nw):
            for b in range(nb):
                m[b] = A[i, p, b] / A[p, p, b]
            for x in range(p, nw):
                for b in range(nb):
                    A[i, x, b] -= m[b] * A[p, x, b]
            for b in range(nb):
                v[i, b] -= m[b] * v[p, b]
    for p in range(nw - 1, -1, -1):
        for b in range(nb):
            f[p, b] = v[p, b]
        for x in range(p + 1, nw):
            for b in range(nb):
                f[p, b] -= A[p, x, b] * f[x, b]
        for b in range(nb):
            f[p, b] /= A[p, p, b]


@numba.njit(cache=True, nogil=True)
def _advance_vehicles(P, R, B2, g):  # pragma: no cover
    """P <- R P + B2 g in place: the vehicles' block coordinates P (2, nv, n_b) over one
    level, block maps R (2, 2, nv, n_b), wheel inputs g (nw, n_b) through B2 (2, nv, nw,
    n_b)."""
    nv, nb = P.shape[1], P.shape[2]
    nw = g.shape[0]
    for i in range(nv):
        for b in range(nb):
            a0, a1 = P[0, i, b], P[1, i, b]
            n0 = R[0, 0, i, b] * a0 + R[0, 1, i, b] * a1
            n1 = R[1, 0, i, b] * a0 + R[1, 1, i, b] * a1
            for w in range(nw):
                n0 += B2[0, i, w, b] * g[w, b]
                n1 += B2[1, i, w, b] * g[w, b]
            P[0, i, b], P[1, i, b] = n0, n1
