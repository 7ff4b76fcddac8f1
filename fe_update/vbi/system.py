"""The coupled vehicle-bridge system of one passage: Newmark constants, blocks, wheel coupling.

Unknowns ``u = [q (n_modes), v (nv)]``, all displacements positive DOWNWARD. With, for every
wheel ``w``, the coupling row ``b_w = [-phi_w(t), a_w]`` (``phi_w`` the deck mode ordinates at
the wheel, :class:`~fe_update.vbi.passage.Passage`; ``a_w`` the vehicle DOF carrying the tyre),
contact spring ``k_w`` and damper ``c_w``, the coupled time-varying equations are

    M u'' + C(t) u' + K(t) u = F(t)
    M = diag(I, M_v)
    K(t) = diag(Omega^2, K_v) + B(t)^T diag(k) B(t)
    C(t) = diag(2 zeta Omega, C_v) + B(t)^T diag(c) B(t)
    F(t) = [phi^T (W + k r + c r'); -a^T (k r + c r')]

(``W`` the static wheel loads, ``r`` the road elevation under the wheel, up +, ``r' =
dr/dt``). The contact force is ``F_w = W_w + k_w (b_w u + r_w) + c_w (b_w u' + r'_w)``
(compression +). The convective term ``v dphi/dx q`` of the deck velocity under a moving wheel
is neglected in the tyre-damper force (it vanishes when tyre damping is zero, the usual case).

Newmark average acceleration (gamma = 1/2, beta = 1/4; Newmark 1959), matrices at the new
time level. The effective matrix is ``K_eff = Pb + B^T G B`` with the constant block diagonal
``Pb = diag(D, V)`` (:class:`ModalBlock` ``D`` diagonal, :class:`VehicleBlock` ``V`` per batch
member) and ``G = diag(k + gamma/(beta dt) c)``; the integrators
(:mod:`fe_update.vbi.integrators`) solve with it by the Woodbury identity.

The packed state of the whole-passage integrators is ``x = [q, v, dq, dv, ddq, ddv]`` (3n,
n = n_modes + nv); :class:`StateLayout` names its slices.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fe_update.errors import InputError
from fe_update.vbi.bridge import ModalBridge
from fe_update.vbi.passage import Passage
from fe_update.vbi.vehicles import VehicleModel

GAMMA, BETA = 0.5, 0.25


@dataclass(frozen=True)
class NewmarkConstants:
    """Newmark average-acceleration integration constants of a step dt (s) (Bathe 1996,
    Table 9.3 naming): a0 = 1/(beta dt^2), a1 = gamma/(beta dt), a2 = 1/(beta dt),
    a3 = 1/(2 beta) - 1, a4 = gamma/beta - 1, a5 = dt/2 (gamma/beta - 2); h = dt/2."""

    dt: float
    a0: float
    a1: float
    a2: float
    a3: float
    a4: float
    a5: float
    h: float

    @classmethod
    def of(cls, dt: float) -> NewmarkConstants:
        return cls(dt, 1 / (BETA * dt**2), GAMMA / (BETA * dt), 1 / (BETA * dt),
                   1 / (2 * BETA) - 1, GAMMA / BETA - 1, dt / 2 * (GAMMA / BETA - 2), 0.5 * dt)


@dataclass(frozen=True)
class VBIState:
    """Batched state at one time level (batch axis first).

    q, dq, ddq : (n_batch, n_modes) modal displacement/velocity/acceleration (down +).
    v, dv, ddv : (n_batch, nv) vehicle DOFs (down +).
    """

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    v: np.ndarray
    dv: np.ndarray
    ddv: np.ndarray

    def take(self, indices) -> VBIState:
        """The selected batch members (ancestor indices from resampling)."""
        i = np.asarray(indices)
        return VBIState(self.q[i], self.dq[i], self.ddq[i], self.v[i], self.dv[i], self.ddv[i])


@dataclass(frozen=True)
class StepOutput:
    """Observations at one time level. disp/vel/acc: (n_batch, n_stations) down +;
    moment_Nm (n_batch, n_stations) sagging + or None; contact_N (n_batch, n_wheels) compr. +."""

    disp_m: np.ndarray
    vel_m_s: np.ndarray
    acc_m_s2: np.ndarray
    moment_Nm: np.ndarray | None
    contact_N: np.ndarray


@dataclass(frozen=True)
class StateLayout:
    """Named slices of the packed state ``x = [q, v, dq, dv, ddq, ddv]`` (last axis, 3n):
    ``u, du, ddu`` the displacement/velocity/acceleration thirds (n each), and within them the
    modal (n_modes) and vehicle (nv) parts."""

    n_modes: int
    n_vehicle: int

    @property
    def n(self) -> int:
        return self.n_modes + self.n_vehicle

    @property
    def size(self) -> int:
        return 3 * self.n

    def _part(self, third: int, modal: bool) -> slice:
        lo = third * self.n + (0 if modal else self.n_modes)
        return slice(lo, lo + (self.n_modes if modal else self.n_vehicle))

    u = property(lambda self: slice(0, self.n))
    du = property(lambda self: slice(self.n, 2 * self.n))
    ddu = property(lambda self: slice(2 * self.n, 3 * self.n))
    q = property(lambda self: self._part(0, True))
    v = property(lambda self: self._part(0, False))
    dq = property(lambda self: self._part(1, True))
    dv = property(lambda self: self._part(1, False))
    ddq = property(lambda self: self._part(2, True))
    ddv = property(lambda self: self._part(2, False))

    def pack(self, s: VBIState) -> np.ndarray:
        """(..., 3n) packed state of a VBIState."""
        return np.concatenate([s.q, s.v, s.dq, s.dv, s.ddq, s.ddv], axis=-1)

    def unpack(self, x: np.ndarray) -> VBIState:
        """VBIState of views into a packed state (..., 3n)."""
        return VBIState(x[..., self.q], x[..., self.dq], x[..., self.ddq], x[..., self.v],
                        x[..., self.dv], x[..., self.ddv])

    def block(self, modal_diagonal, vehicle: np.ndarray) -> np.ndarray:
        """Block-diagonal (..., n, n) matrix: a modal diagonal (n_modes,) and a vehicle block
        (..., nv, nv) (leading batch axes taken from the vehicle block)."""
        out = np.zeros(vehicle.shape[:-2] + (self.n, self.n))
        diag = np.arange(self.n_modes)
        out[..., diag, diag] = modal_diagonal
        out[..., self.n_modes:, self.n_modes:] = vehicle
        return out

    def coupling_rows(self, phi: np.ndarray, contact_dof: np.ndarray, lead=()) -> np.ndarray:
        """Wheel coupling rows B = [-phi, a] (*lead, n_wheels, n) from deck ordinates phi
        (broadcastable to (*lead, n_wheels, n_modes)) and the vehicle's contact_dof."""
        B = np.empty(tuple(lead) + contact_dof.shape[:1] + (self.n,))
        B[..., : self.n_modes] = -phi
        B[..., self.n_modes:] = contact_dof
        return B


@dataclass(frozen=True)
class ModalBlock:
    """The bridge's part of the Newmark system, common to the batch: kb = Omega^2, cb = 2 zeta
    Omega, D = a0 + a1 cb + kb (n_modes,) and the deck compliance under the wheels
    S_deck = phi D^-1 phi^T (n_steps, n_wheels, n_wheels).

    ``cache``: integrators' kernels that depend on the bridge, the time grid and the wheel
    positions but not on the vehicle parameters (the particle batch's block kernels), kept
    for every system that shares this block (:meth:`CoupledSystem.with_vehicle` and
    :meth:`~CoupledSystem.take` reuse it, as they reuse the deck ordinates)."""

    kb: np.ndarray
    cb: np.ndarray
    D: np.ndarray
    S_deck: np.ndarray
    cache: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def of(cls, bridge: ModalBridge, passage: Passage, c: NewmarkConstants) -> ModalBlock:
        w, z = bridge.omega, bridge.damping_ratios
        cb = 2 * z * w
        kb = w**2
        D = c.a0 + c.a1 * cb + kb
        return cls(kb, cb, D, (passage.phi / D) @ np.swapaxes(passage.phi, 1, 2))


@dataclass(frozen=True)
class VehicleBlock:
    """The vehicles' part, per batch member: contact stiffness k_c and damping c_c (n_batch,
    n_wheels), static wheel loads (n_batch, n_wheels) N and, for vehicles with DOFs, the
    Woodbury blocks V^-1 (n_batch, nv, nv) with V = K_v + a1 C_v + a0 M_v, VA = V^-1 A^T
    (n_batch, nv, n_wheels), AVA = A V^-1 A^T (n_batch, n_wheels, n_wheels) and G^-1 =
    1/(k_c + a1 c_c) (n_batch, n_wheels)."""

    k_c: np.ndarray
    c_c: np.ndarray
    static_load_N: np.ndarray
    Vinv: np.ndarray | None = None
    VA: np.ndarray | None = None
    AVA: np.ndarray | None = None
    Ginv: np.ndarray | None = None

    @classmethod
    def of(cls, veh: VehicleModel, c: NewmarkConstants) -> VehicleBlock:
        if veh.n_dof == 0:
            return cls(veh.contact_k_N_m, veh.contact_c_Ns_m, veh.static_load_N)
        A = veh.contact_dof
        Vinv = np.linalg.inv(veh.K + c.a1 * veh.C + c.a0 * veh.M)
        VA = np.einsum("bij,wj->biw", Vinv, A)
        AVA = np.einsum("vi,biw->bvw", A, VA)
        Ginv = 1.0 / (veh.contact_k_N_m + c.a1 * veh.contact_c_Ns_m)
        return cls(veh.contact_k_N_m, veh.contact_c_Ns_m, veh.static_load_N, Vinv, VA, AVA,
                   Ginv)


@dataclass(frozen=True)
class CoupledSystem:
    """The coupled equations of one passage for a batch of vehicles (see module docstring).

    Build with :meth:`of`; :meth:`with_vehicle` and :meth:`take` make new systems from the
    parts (the passage and the modal block are reused when only the vehicle changes).
    """

    bridge: ModalBridge
    vehicle: VehicleModel
    passage: Passage
    newmark: NewmarkConstants
    modal: ModalBlock
    wheels: VehicleBlock
    layout: StateLayout

    @classmethod
    def of(cls, bridge: ModalBridge, vehicle: VehicleModel, passage: Passage) -> CoupledSystem:
        c = NewmarkConstants.of(passage.dt_s)
        return cls(bridge, vehicle, passage, c, ModalBlock.of(bridge, passage, c),
                   VehicleBlock.of(vehicle, c), StateLayout(bridge.n_modes, vehicle.n_dof))

    def with_vehicle(self, vehicle: VehicleModel, passage: Passage | None = None
                     ) -> CoupledSystem:
        """The same bridge and time grid with other vehicle parameters (same model and wheel
        geometry) and optionally a passage under another road; the deck ordinates and the
        modal block are reused. The road's rate is added when the new vehicle needs it."""
        passage = passage or self.passage
        if not passage.fits(vehicle) or vehicle.n_dof != self.vehicle.n_dof:
            raise InputError(f"with_vehicle: a {vehicle.kind} vehicle with {vehicle.n_wheels} "
                             f"wheels does not fit this passage's wheel geometry; expected "
                             f"the same model and wheel geometry as the template")
        if np.any(vehicle.contact_c_Ns_m) and not passage.has_road_rate:
            passage = passage.with_road(passage.road, rate=True)
        if passage.road.n_batch not in (1, vehicle.n_batch):
            raise InputError(f"road has {passage.road.n_batch} samples but the vehicle batch "
                             f"has {vehicle.n_batch}; expected 1 or {vehicle.n_batch}")
        return CoupledSystem(self.bridge, vehicle, passage, self.newmark, self.modal,
                             VehicleBlock.of(vehicle, self.newmark), self.layout)

    def take(self, indices) -> CoupledSystem:
        """The system of the selected batch members (vehicle and, if batched, road)."""
        i = np.asarray(indices)
        vehicle = self.vehicle.take(i)
        return CoupledSystem(self.bridge, vehicle, self.passage.take(i), self.newmark,
                             self.modal, VehicleBlock.of(vehicle, self.newmark), self.layout)

    @property
    def n_batch(self) -> int:
        return self.vehicle.n_batch

    def shared_vehicle(self) -> bool:
        """True when every batch member has the same vehicle parameters (a Monte Carlo over
        roads): then K_eff(t) is common to the batch and is formed once per step."""
        veh = self.vehicle
        arrays = (veh.M, veh.C, veh.K, veh.contact_k_N_m, veh.contact_c_Ns_m, veh.static_load_N)
        return all(bool(np.all(a == a[:1])) for a in arrays)

    def road(self, k: int):
        """Road elevation and rate under the wheels at step k: (n_batch or 1, n_wheels)."""
        return self.passage.road_r[:, k], self.passage.road_dr[:, k]

    def force(self, k: int):
        """Load vector parts at step k: f_q (n_b, n_modes), f_v (n_b, nv)."""
        r, dr = self.road(k)
        phi, wh = self.passage.phi[k], self.wheels
        if self.vehicle.n_dof == 0:
            return wh.static_load_N @ phi, np.zeros((self.n_batch, 0))
        road_force = wh.k_c * r + wh.c_c * dr  # (n_b, n_w)
        f_q = (wh.static_load_N + road_force) @ phi
        f_v = -road_force @ self.vehicle.contact_dof
        return f_q, f_v

    def damping_times(self, k: int, xq, xv):
        """C(t_k) [xq; xv] -> (n_b, n_modes), (n_b, nv)."""
        veh = self.vehicle
        cq = self.modal.cb * xq
        if veh.n_dof == 0:
            return cq, xv
        cv = np.einsum("bij,bj->bi", veh.C, xv)
        if np.any(self.wheels.c_c):
            phi = self.passage.phi[k]
            bx = xv @ veh.contact_dof.T - xq @ phi.T
            cbx = self.wheels.c_c * bx
            cq = cq - cbx @ phi
            cv = cv + cbx @ veh.contact_dof
        return cq, cv

    def initial_state(self) -> VBIState:
        """Static equilibrium of the coupled system at k = 0 (dense static solve)."""
        veh, nb, nm = self.vehicle, self.n_batch, self.bridge.n_modes
        fq, fv = self.force(0)
        if veh.n_dof == 0:
            q = fq / self.modal.kb
            v = np.zeros((nb, 0))
        else:
            B = self.layout.coupling_rows(self.passage.phi[0], veh.contact_dof, (nb,))
            K = np.einsum("bw,bwi,bwj->bij", self.wheels.k_c, B, B)
            K[:, np.arange(nm), np.arange(nm)] += self.modal.kb
            K[:, nm:, nm:] += veh.K
            u = np.linalg.solve(K, np.concatenate([fq, fv], 1)[..., None])[..., 0]
            q, v = u[:, :nm], u[:, nm:]
        zq, zv = np.zeros_like(q), np.zeros_like(v)
        return VBIState(q, zq, zq.copy(), v, zv, zv.copy())

    def contact_forces(self, state: VBIState, k: int) -> np.ndarray:
        """Contact forces (n_batch, n_wheels) N, compression +, at time index k."""
        wh = self.wheels
        if self.vehicle.n_dof == 0:
            return np.broadcast_to(wh.static_load_N, (self.n_batch, self.vehicle.n_wheels)).copy()
        r, dr = self.road(k)
        A, phi = self.vehicle.contact_dof, self.passage.phi[k]
        delta = state.v @ A.T - state.q @ phi.T + r
        ddelta = state.dv @ A.T - state.dq @ phi.T + dr
        return wh.static_load_N + wh.k_c * delta + wh.c_c * ddelta

    def output(self, state: VBIState, k: int) -> StepOutput:
        """Station responses and contact forces of a state at time index k."""
        ps, pm = self.passage.station_phi, self.passage.station_moment
        moment = state.q @ pm.T if pm is not None else None
        return StepOutput(state.q @ ps.T, state.dq @ ps.T, state.ddq @ ps.T, moment,
                          self.contact_forces(state, k))
