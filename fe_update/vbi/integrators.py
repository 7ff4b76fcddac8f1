"""Integrators of the coupled system behind one small interface, and the Woodbury step loop.

Every integrator wraps a :class:`~fe_update.vbi.system.CoupledSystem` and offers

- ``step(state, k) -> (state, StepOutput)``: advance the batch from time index k to k + 1 by
  the Newmark recursion solved with the Woodbury identity (the particle-filter API; the same
  recursion for every integrator);
- ``output(state, k)``: station responses and contact forces of a state;
- ``take(indices)``: the same integrator over selected batch members;
- ``simulate(record_vehicle, record_modal) -> VBIResponse``: the whole passage, recorded by
  the integrator's own path (:meth:`Integrator.record`).

Paths: :class:`StepLoop` (this module: the step loop, memory-lean, for large batches),
:class:`~fe_update.vbi.dense.DenseChunks` (per-step dense K_eff^-1 formed per chunk, for one
or a few passages), :class:`~fe_update.vbi.shared.SharedVehicleMap` (one linear map per step
for a batch sharing its vehicle) and, for sensor accelerations of many different vehicles,
:class:`~fe_update.vbi.particles.ParticleBatch`.

Woodbury step (see :mod:`fe_update.vbi.system`): ``K_eff^-1 f = y - Pb^-1 B^T z`` with
``y = Pb^-1 f``, ``z = (G^-1 + B Pb^-1 B^T)^-1 B y``, so a step costs O(n_batch (n_wheels
n_modes + nv^2 + n_wheels^3)) instead of a dense (n_modes + nv)^3 solve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fe_update.vbi.system import GAMMA, CoupledSystem, StepOutput, VBIState


@dataclass(frozen=True)
class Recording:
    """What a whole-passage run keeps besides the station responses and contact forces: the
    vehicle DOF histories (vehicle) and the modal coordinates (modal)."""

    vehicle: bool = True
    modal: bool = False


@dataclass(frozen=True)
class VBIResponse:
    """A complete batched passage.

    time_s (n_steps,) from the front-wheel entrance (negative on a run-up approach);
    disp_m, vel_m_s, acc_m_s2 (n_batch, n_steps, n_stations) down +; moment_Nm same shape
    (sagging +) or None for FE-mode bridges; contact_N (n_batch, n_steps, n_wheels) compression +;
    static_load_N (n_batch, n_wheels); vehicle_disp/vel/acc (n_batch, n_steps, nv) or None when
    not recorded; modal_q (n_batch, n_steps, n_modes) or None; wheel_x_m (n_steps, n_wheels);
    loss_of_contact (n_batch, n_wheels) True where the contact force reached <= 0.
    """

    time_s: np.ndarray
    station_xy_m: np.ndarray
    disp_m: np.ndarray
    vel_m_s: np.ndarray
    acc_m_s2: np.ndarray
    moment_Nm: np.ndarray | None
    contact_N: np.ndarray
    static_load_N: np.ndarray
    vehicle_disp: np.ndarray | None
    vehicle_vel: np.ndarray | None
    vehicle_acc: np.ndarray | None
    modal_q: np.ndarray | None
    wheel_x_m: np.ndarray
    loss_of_contact: np.ndarray
    wheel_names: tuple[str, ...]
    dof_names: tuple[str, ...]
    dt_s: float


def empty_record(system: CoupledSystem, recording: Recording) -> dict:
    """Preallocated output histories (n_batch, n_steps, .) of the requested quantities."""
    nb, ns = system.n_batch, system.passage.n_steps
    n_st, nw = system.passage.stations_xy_m.shape[0], system.vehicle.n_wheels
    nv, nm = system.vehicle.n_dof, system.bridge.n_modes
    rec = {
        "disp": np.empty((nb, ns, n_st)),
        "vel": np.empty((nb, ns, n_st)),
        "acc": np.empty((nb, ns, n_st)),
        "contact": np.empty((nb, ns, nw)),
    }
    if system.passage.station_moment is not None:
        rec["moment"] = np.empty((nb, ns, n_st))
    if recording.vehicle:
        rec.update({k: np.empty((nb, ns, nv)) for k in ("v", "dv", "ddv")})
    if recording.modal:
        rec["q"] = np.empty((nb, ns, nm))
    return rec


def response_of(system: CoupledSystem, rec: dict) -> VBIResponse:
    """The VBIResponse of a record of histories (keys of :func:`empty_record`)."""
    contact, p = rec["contact"], system.passage
    return VBIResponse(
        time_s=p.time_s,
        station_xy_m=p.stations_xy_m,
        disp_m=rec["disp"],
        vel_m_s=rec["vel"],
        acc_m_s2=rec["acc"],
        moment_Nm=rec.get("moment"),
        contact_N=contact,
        static_load_N=np.broadcast_to(system.wheels.static_load_N, contact[:, 0].shape).copy(),
        vehicle_disp=rec.get("v"),
        vehicle_vel=rec.get("dv"),
        vehicle_acc=rec.get("ddv"),
        modal_q=rec.get("q"),
        wheel_x_m=p.wheel_x_m,
        loss_of_contact=np.any(contact <= 0.0, axis=1),
        wheel_names=system.vehicle.wheel_names,
        dof_names=system.vehicle.dof_names,
        dt_s=p.dt_s,
    )


def woodbury_solve(system: CoupledSystem, k: int, fq, fv):
    """K_eff(t_k)^-1 [fq; fv] by the Woodbury identity (module docstring): (n_b, n_modes),
    (n_b, nv)."""
    D, wh = system.modal.D, system.wheels
    yq = fq / D
    if system.vehicle.n_dof == 0:
        return yq, fv
    yv = np.einsum("bij,bj->bi", wh.Vinv, fv)
    phi = system.passage.phi[k]
    s = yv @ system.vehicle.contact_dof.T - yq @ phi.T
    cap = wh.AVA + system.modal.S_deck[k][None]
    idx = np.arange(cap.shape[-1])
    cap[:, idx, idx] += wh.Ginv
    z = np.linalg.solve(cap, s[..., None])[..., 0]
    return yq + (z @ phi) / D, yv - np.einsum("biw,bw->bi", wh.VA, z)


class Integrator:
    """The interface of every integrator (module docstring); subclasses give :meth:`record`."""

    def __init__(self, system: CoupledSystem):
        self.system = system

    def step(self, state: VBIState, k: int) -> tuple[VBIState, StepOutput]:
        """Advance the batch from time index k to k + 1 (Newmark average acceleration)."""
        s, c = self.system, self.system.newmark
        if not 0 <= k < s.passage.n_steps - 1:
            raise IndexError(f"step index {k} outside 0..{s.passage.n_steps - 2}")
        k1 = k + 1
        fq, fv = s.force(k1)
        mq = c.a0 * state.q + c.a2 * state.dq + c.a3 * state.ddq
        mv_vec = c.a0 * state.v + c.a2 * state.dv + c.a3 * state.ddv
        mv = np.einsum("bij,bj->bi", s.vehicle.M, mv_vec)
        cq, cv = s.damping_times(
            k1,
            c.a1 * state.q + c.a4 * state.dq + c.a5 * state.ddq,
            c.a1 * state.v + c.a4 * state.dv + c.a5 * state.ddv,
        )
        q, v = woodbury_solve(s, k1, fq + mq + cq, fv + mv + cv)
        ddq = c.a0 * (q - state.q) - c.a2 * state.dq - c.a3 * state.ddq
        ddv = c.a0 * (v - state.v) - c.a2 * state.dv - c.a3 * state.ddv
        dq = state.dq + c.dt * ((1 - GAMMA) * state.ddq + GAMMA * ddq)
        dv = state.dv + c.dt * ((1 - GAMMA) * state.ddv + GAMMA * ddv)
        new = VBIState(q, dq, ddq, v, dv, ddv)
        return new, s.output(new, k1)

    def output(self, state: VBIState, k: int) -> StepOutput:
        return self.system.output(state, k)

    def take(self, indices) -> Integrator:
        """The same integrator over the selected batch members."""
        return type(self)(self.system.take(indices))

    def record(self, recording: Recording) -> dict:
        """Histories of the whole passage (keys of :func:`empty_record`)."""
        raise NotImplementedError

    def simulate(self, record_vehicle: bool = True, record_modal: bool = False) -> VBIResponse:
        """The whole passage for the batch; see :class:`VBIResponse`."""
        rec = self.record(Recording(record_vehicle, record_modal))
        return response_of(self.system, rec)


class StepLoop(Integrator):
    """The Woodbury step loop over the whole passage: memory n_batch n_steps (n_stations +
    n_wheels [+ 3 nv] [+ n_modes]); best for large batches of different vehicles."""

    def record(self, recording: Recording) -> dict:
        rec = empty_record(self.system, recording)
        state = self.system.initial_state()
        out = self.output(state, 0)
        for k in range(self.system.passage.n_steps):
            if k > 0:
                state, out = self.step(state, k - 1)
            rec["disp"][:, k], rec["vel"][:, k], rec["acc"][:, k] = (
                out.disp_m,
                out.vel_m_s,
                out.acc_m_s2,
            )
            rec["contact"][:, k] = out.contact_N
            if "moment" in rec:
                rec["moment"][:, k] = out.moment_Nm
            if recording.vehicle:
                rec["v"][:, k], rec["dv"][:, k], rec["ddv"][:, k] = state.v, state.dv, state.ddv
            if recording.modal:
                rec["q"][:, k] = state.q
        return rec
