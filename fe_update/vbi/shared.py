"""Shared-vehicle integrator: one linear map per step for a batch that differs only in roads.

When every batch member has the same vehicle (a Monte Carlo over roughness samples) K_eff(t) is
common to the batch, so the Newmark step is one linear map ``x_k = T_k x_{k-1} + g_k`` of the
packed state ``x = [u, u', u'']`` (3n) with ``T_k = T0 + U_k V_k``: a constant part plus a
rank 2 n_wheels wheel coupling (:func:`shared_constants`, :func:`shared_coupling`). The
factors and the road loads g_k of all members are formed per chunk of steps with stacked
products, so a step is a (3n, 3n) product with the constant T0 plus two thin ones, without
ever forming T_k. The same recursion as the step loop (equal to round-off). States are kept
per chunk only (memory n_batch chunk 3n).
"""

from __future__ import annotations

import numpy as np

from fe_update.parallel import blas_controller
from fe_update.vbi.integrators import Integrator, Recording, empty_record
from fe_update.vbi.system import CoupledSystem

CHUNK = 128  # steps per chunk of prebuilt per-step factors (memory ~ CHUNK 3n 2 n_wheels)


def shared_constants(system: CoupledSystem) -> dict:
    """Step-independent parts of the shared-vehicle (member 0) Newmark map.

    With the state ``x = [u, u', u'']`` (3n) and h = dt/2, the load-free map of one step
    is ``T_k = T0 + U_k V_k``: ``T0 = [Pb^-1 Q0; h Pb^-1 R0 + [0, I, h I]; Pb^-1 R0]`` with
    the constant block diagonal ``Pb`` and the history operators ``Q0 = [a0 M + a1 C, a2 M +
    a4 C, a3 M + a5 C]`` and ``R0 = [-a0 K, (a0 a4 - a1 a2) C - a2 K, (a0 a5 - a1 a3) C -
    a3 K]`` of the uncoupled system (the acceleration rows from ``a0 X M = I - X (a1 C +
    K)``, which avoids the cancellation in ``a0 (u_k - u_{k-1})``); U_k V_k is the rank
    2 n_wheels wheel coupling of :func:`shared_coupling`. Returns T0, -[Q0 | R0] (n, 6n) by
    its blocks (block diagonal: (6, n_modes) modal diagonals and the (nv, 6 nv) vehicle
    rows), Vinv (nv, nv), AV = A V^-1 (n_wheels, nv), cap0 = A V^-1 A^T + G^-1
    (n_wheels, n_wheels) and the member-0 contact stiffness/damping (n_wheels,).
    """
    veh, lay, c = system.vehicle, system.layout, system.newmark
    nm, n = lay.n_modes, lay.n
    a0, a1, a2, a3, a4, a5, h = c.a0, c.a1, c.a2, c.a3, c.a4, c.a5, c.h
    kc, cc = veh.contact_k_N_m[0], veh.contact_c_Ns_m[0]
    Vinv = np.linalg.inv(veh.K[0] + a1 * veh.C[0] + a0 * veh.M[0])
    diag = np.arange(nm)
    Pinv = lay.block(1.0 / system.modal.D, Vinv)
    M, C = lay.block(1.0, veh.M[0]), lay.block(system.modal.cb, veh.C[0])
    K = lay.block(system.modal.kb, veh.K[0])
    Q0 = np.concatenate([a0 * M + a1 * C, a2 * M + a4 * C, a3 * M + a5 * C], axis=1)
    cA, cB = a0 * a4 - a1 * a2, a0 * a5 - a1 * a3
    R0 = np.concatenate([-a0 * K, cA * C - a2 * K, cB * C - a3 * K], axis=1)
    QR0 = np.concatenate([Q0, R0], axis=1).reshape(n, 6, n)
    T0 = np.empty((3 * n, 3 * n))
    T0[lay.u] = Pinv @ Q0
    T0[lay.ddu] = Pinv @ R0
    T0[lay.du] = h * T0[lay.ddu]
    idx = np.arange(n)
    T0[n + idx, n + idx] += 1.0
    T0[n + idx, 2 * n + idx] += h
    AV = veh.contact_dof @ Vinv
    cap0 = AV @ veh.contact_dof.T + np.diag(1.0 / (kc + a1 * cc))
    return {
        "T0": T0, "mQR0_modal": -QR0[diag, :, diag].T,
        "mQR0_vehicle": -QR0[nm:, :, nm:].reshape(n - nm, -1),
        "Vinv": Vinv, "AV": AV,
        "cap0": cap0, "kc": kc, "cc": cc, "coef_k": np.array([-a0, -a2, -a3]),
        "coef_cq": np.array([a1, a4, a5]), "coef_cr": np.array([0.0, cA, cB]),
    }


def _coupling_rows_v(system: CoupledSystem, ks, c: dict, W, B):
    """V (len(ks), 2 n_wheels, 3n) = [E_Q; E_R] interleaved per wheel (see
    :func:`shared_coupling`)."""
    lay = system.layout
    nm, n, nc, nw = lay.n_modes, lay.n, ks.size, system.vehicle.n_wheels
    # rows of V interleaved per wheel, (E_Q, E_R) of wheel 0, then wheel 1, ...
    # V = -W [Q0 | R0]: block diagonal, so modal columns scale and vehicle columns multiply
    V6 = np.empty((nc * nw, 6, n))
    Wf = W.reshape(-1, n)
    np.multiply(Wf[:, None, :nm], c["mQR0_modal"], out=V6[..., :nm])
    V6[..., nm:] = (Wf[:, nm:] @ c["mQR0_vehicle"]).reshape(-1, 6, n - nm)
    V = V6.reshape(nc, 2 * nw, 3 * n)
    WB = W @ np.swapaxes(B, 1, 2)
    # D_R = [-a0, -a2, -a3] (x) k B and D_Q = [a1, a4, a5] (x) c B: W B^T D acts on k B
    kB = c["kc"][:, None] * B
    kd = (kB - WB @ kB)[:, :, None, :]
    V[:, 1::2] += (kd * c["coef_k"][:, None]).reshape(nc, nw, 3 * n)
    if np.any(c["cc"]):
        cB = c["cc"][:, None] * B
        cd = (cB - WB @ cB)[:, :, None, :]
        V[:, 0::2] += (cd * c["coef_cq"][:, None]).reshape(nc, nw, 3 * n)
        V[:, 1::2] += (cd * c["coef_cr"][:, None]).reshape(nc, nw, 3 * n)
    return V


def shared_coupling(system: CoupledSystem, ks, c: dict, n_extra: int = 0):
    """Wheel-coupling factors of the shared-vehicle map for the steps ks.

    By Woodbury, ``X = K_eff^-1 = Pb^-1 - Pb^-1 B^T W`` with the coupling rows B_k
    (n_wheels, n) and ``W = (G^-1 + B Pb^-1 B^T)^-1 B Pb^-1``, so ``X Q_k = Pb^-1 Q0 + Pb^-1
    B^T E_Q`` and ``X R_k = Pb^-1 R0 + Pb^-1 B^T E_R`` with ``E_Q = D_Q - W Q0 - W B^T D_Q``
    (``Q_k = Q0 + B^T D_Q``, D_Q from the tyre dampers) and the same for R. Returns U
    (len(ks), 3n, 2 n_wheels + n_extra) = [Pb^-1 B^T, 0; 0, h Pb^-1 B^T; 0, Pb^-1 B^T] with
    the columns interleaved per wheel (E_Q row, E_R row) and n_extra trailing zero columns
    (room for a load), V (len(ks), 2 n_wheels, 3n) = [E_Q; E_R] interleaved the same way
    (so T_k = T0 + U_k V_k), W (len(ks), n_wheels, n) and Pb^-1 B^T (len(ks), n, n_wheels).
    """
    veh, lay = system.vehicle, system.layout
    nm, n, nc, nw = lay.n_modes, lay.n, ks.size, veh.n_wheels
    B = lay.coupling_rows(system.passage.phi[ks], veh.contact_dof, (nc,))
    PBt = np.empty_like(B)  # (Pb^-1 B^T)^T = B Pb^-1
    PBt[..., :nm] = B[..., :nm] / system.modal.D
    PBt[..., nm:] = c["AV"]
    # B Pb^-1 B^T = phi D^-1 phi^T + A V^-1 A^T; the capacitance is a small, well
    # conditioned compliance matrix (tyre compliance on the diagonal), inverted per step
    W = np.linalg.inv(system.modal.S_deck[ks] + c["cap0"]) @ PBt  # (nc, nw, n)
    V = _coupling_rows_v(system, ks, c, W, B)
    PB = np.swapaxes(PBt, 1, 2)
    U = np.zeros((nc, 3 * n, 2 * nw + n_extra))
    U[:, lay.u, 0 : 2 * nw : 2] = PB
    U[:, lay.ddu, 1 : 2 * nw : 2] = PB
    U[:, lay.du, 1 : 2 * nw : 2] = system.newmark.h * PB
    return U, V, W, PB


def shared_loads(system: CoupledSystem, ks, c: dict, W, PB, out=None):
    """Load part of the shared-vehicle map for every road member at the steps ks:
    (len(ks), 3n, n_road) = [X F; h a0 X F; a0 X F] (members on the last axis; written
    into out when given), with ``X F = Pb^-1 F - Pb^-1 B^T (W F)`` (Woodbury, see
    :func:`shared_coupling`)."""
    veh, p, nm = system.vehicle, system.passage, system.layout.n_modes
    kc, cc, P = c["kc"], c["cc"], veh.static_load_N[0]
    road_force = np.moveaxis(kc * p.road_r[:, ks] + cc * p.road_dr[:, ks], 0, 2)  # (nc, nw, nr)
    F = np.empty((ks.size, W.shape[-1], road_force.shape[-1]))
    np.matmul(np.swapaxes(p.phi[ks], 1, 2), P[:, None] + road_force, out=F[:, :nm])
    np.matmul(-veh.contact_dof.T, road_force, out=F[:, nm:])
    XF = PB @ (W @ F)
    np.subtract(F[:, :nm] / system.modal.D[:, None], XF[:, :nm], out=XF[:, :nm])
    np.subtract(c["Vinv"] @ F[:, nm:], XF[:, nm:], out=XF[:, nm:])
    a0, h, n = system.newmark.a0, system.newmark.h, XF.shape[1]
    if out is None:
        out = np.empty((ks.size, 3 * n, XF.shape[2]))
    out[:, :n] = XF
    np.multiply(XF, h * a0, out=out[:, n : 2 * n])
    np.multiply(XF, a0, out=out[:, 2 * n :])
    return out


def record_states(system: CoupledSystem, rec: dict, xs: np.ndarray, k0: int) -> None:
    """Write the outputs of the states xs (nc, n_batch, 3n) at steps k0..k0+nc-1."""
    lay, p, wh = system.layout, system.passage, system.wheels
    sl = slice(k0, k0 + xs.shape[0])
    q, v, dq, dv = xs[..., lay.q], xs[..., lay.v], xs[..., lay.dq], xs[..., lay.dv]
    ddq = xs[..., lay.ddq]
    ps, A, phi = p.station_phi, system.vehicle.contact_dof, p.phi[sl]
    rec["disp"][:, sl] = np.swapaxes(q @ ps.T, 0, 1)
    rec["vel"][:, sl] = np.swapaxes(dq @ ps.T, 0, 1)
    rec["acc"][:, sl] = np.swapaxes(ddq @ ps.T, 0, 1)
    delta = v @ A.T - np.einsum("kbm,kwm->kbw", q, phi) + np.swapaxes(p.road_r[:, sl], 0, 1)
    ddelta = dv @ A.T - np.einsum("kbm,kwm->kbw", dq, phi) + np.swapaxes(p.road_dr[:, sl], 0, 1)
    rec["contact"][:, sl] = np.swapaxes(
        wh.static_load_N + wh.k_c * delta + wh.c_c * ddelta, 0, 1
    )
    if "moment" in rec:
        rec["moment"][:, sl] = np.swapaxes(q @ p.station_moment.T, 0, 1)
    if "v" in rec:
        rec["v"][:, sl] = np.swapaxes(v, 0, 1)
        rec["dv"][:, sl] = np.swapaxes(dv, 0, 1)
        rec["ddv"][:, sl] = np.swapaxes(xs[..., lay.ddv], 0, 1)
    if "q" in rec:
        rec["q"][:, sl] = np.swapaxes(q, 0, 1)


class SharedVehicleMap(Integrator):
    """Histories for a batch sharing one vehicle (only the roads differ); module docstring."""

    def record(self, recording: Recording) -> dict:
        s = self.system
        nb, ns, lay = s.n_batch, s.passage.n_steps, s.layout
        rec = empty_record(s, recording)
        x0 = lay.pack(s.initial_state())
        record_states(s, rec, x0[None], 0)
        chunk = int(np.clip(4e6 // (nb * lay.size), 16, CHUNK))
        c = shared_constants(s)
        # members on the last axis: each product is contiguous; one passage keeps 1-D vectors
        # and carries its load as an extra column of U (coefficient 1 appended to e)
        single = nb == 1
        xs = np.empty((chunk + 1, lay.size) if single else (chunk + 1, lay.size, nb))
        xs[0] = x0[0] if single else x0.T
        # one BLAS thread: the products are too small to gain from threads, and on a shared
        # machine (or under joblib workers) extra BLAS threads slow the loop several-fold
        with blas_controller().limit(limits=1, user_api="blas"):
            for k0 in range(1, ns, chunk):
                ks = np.arange(k0, min(k0 + chunk, ns))
                nc = self._run_chunk(xs, ks, c, single)
                states = xs[1 : nc + 1]
                record_states(s, rec, states[:, None] if single else np.swapaxes(states, 1, 2),
                              k0)
                xs[0] = xs[nc]
        return rec

    def _run_chunk(self, xs, ks, c: dict, single: bool) -> int:
        """The steps ks of ``x_k = T0 x_{k-1} + U_k (V_k x_{k-1}) + g_k`` into xs[1:]."""
        s, m = self.system, 2 * self.system.vehicle.n_wheels
        nc = ks.size
        U, V, W, PB = shared_coupling(s, ks, c, int(single))
        G = shared_loads(s, ks, c, W, PB, U[..., m:] if single else None)
        T0dot, add = c["T0"].dot, np.add
        e = np.ones(m + 1) if single else np.empty((m, xs.shape[-1]))
        tmp = np.empty(xs.shape[1:])
        # bound methods and lists of views: the step is call-overhead bound
        ev, Vs, Us, Gs, xl = e[:m], list(V), list(U), list(G), list(xs)
        for j in range(nc):
            x, nxt = xl[j], xl[j + 1]
            Vs[j].dot(x, out=ev)
            T0dot(x, out=nxt)
            Us[j].dot(e, out=tmp)
            add(nxt, tmp, out=nxt)
            if not single:
                add(nxt, Gs[j], out=nxt)
        return nc
