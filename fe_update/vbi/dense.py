"""Dense per-chunk integrator: K_eff^-1 of a chunk of steps formed at once (few passages).

The same Newmark recursion as :meth:`fe_update.vbi.integrators.Integrator.step` (equal to
round-off): for a chunk of steps the per-step inverse ``K_eff^-1 = Pb^-1 - Pb^-1 B^T
(G^-1 + B Pb^-1 B^T)^-1 B Pb^-1`` (Woodbury) and the loads are formed with stacked products,
so each step is two small mat-vecs on the packed state ``x = [u, u', u'']``. Fastest for one
or a few passages; memory n_batch n_steps 3n for the state history.
"""

from __future__ import annotations

import numpy as np

from fe_update.vbi.integrators import Integrator, Recording
from fe_update.vbi.system import CoupledSystem

CHUNK = 256  # steps per chunk of dense per-step operators


def dense_operators(system: CoupledSystem, ks: np.ndarray):
    """For steps ks: K_eff^-1 (len(ks), n_b, n, n) by the Woodbury identity, the load
    F (len(ks), n_b, n) and the coupling rows B (len(ks), n_b, n_w, n)."""
    veh, lay, wh, p = system.vehicle, system.layout, system.wheels, system.passage
    nm, nb, n = lay.n_modes, system.n_batch, lay.n
    nc = ks.size
    B = lay.coupling_rows(p.phi[ks][:, None], veh.contact_dof, (nc, nb))
    Pinv = lay.block(1.0 / system.modal.D, wh.Vinv)
    PB = np.einsum("bij,kbwj->kbiw", Pinv, B)
    cap = wh.AVA[None] + system.modal.S_deck[ks][:, None]
    idx = np.arange(veh.n_wheels)
    cap[..., idx, idx] += wh.Ginv[None]
    W = np.linalg.solve(cap, np.swapaxes(PB, -1, -2))
    X = Pinv[None] - PB @ W
    r, dr = p.road_r[:, ks], p.road_dr[:, ks]
    road_force = np.swapaxes(wh.k_c[:, None] * r + wh.c_c[:, None] * dr, 0, 1)
    F = np.zeros((nc, nb, n))
    F[..., :nm] = np.einsum("kbw,kwm->kbm", wh.static_load_N[None] + road_force, p.phi[ks])
    F[..., nm:] = -road_force @ veh.contact_dof
    return X, F, B


def history_operator(system: CoupledSystem, C: np.ndarray) -> np.ndarray:
    """Q = [a0 M + a1 C, a2 M + a4 C, a3 M + a5 C] (..., n, 3n): the right-hand side of a
    Newmark step is F + Q x_k, for the damping matrix C (..., n, n)."""
    c, M = system.newmark, system.layout.block(1.0, system.vehicle.M)
    return np.concatenate([c.a0 * M + c.a1 * C, c.a2 * M + c.a4 * C, c.a3 * M + c.a5 * C],
                          axis=-1)


class DenseChunks(Integrator):
    """Per-step dense K_eff^-1 formed in chunks (module docstring)."""

    def history(self, chunk: int = CHUNK) -> np.ndarray:
        """State history (n_batch, n_steps, 3 n) [u, u', u'']."""
        s = self.system
        lay, nb, ns = s.layout, s.n_batch, s.passage.n_steps
        x = np.empty((nb, ns, lay.size))
        x[:, 0] = lay.pack(s.initial_state())
        C0 = lay.block(s.modal.cb, s.vehicle.C)
        damped_tyres = bool(np.any(s.wheels.c_c))
        Q0 = history_operator(s, C0)
        # one passage: drop the batch axis so each step is two plain mat-vecs
        single = nb == 1
        xs = x[0] if single else np.swapaxes(x, 0, 1)  # (n_steps, [n_b,] 3n) view
        for k0 in range(1, ns, chunk):
            ks = np.arange(k0, min(k0 + chunk, ns))
            X, F, B = dense_operators(s, ks)
            Qk = (
                history_operator(s, C0[None] + np.einsum("bw,kbwi,kbwj->kbij", s.wheels.c_c,
                                                         B, B))
                if damped_tyres
                else Q0[None]
            )
            if single:
                X, F, Qk = X[:, 0], F[:, 0], Qk[:, 0]
            self._run_chunk(xs, ks, X, F, Qk, damped_tyres, single)
        return x

    def _run_chunk(self, xs, ks, X, F, Qk, damped_tyres: bool, single: bool) -> None:
        """Steps ks of the recursion u_{k} = X_k (F_k + Q_k x_{k-1}), then the Newmark
        acceleration and velocity updates, written into the history view xs."""
        c, lay = self.system.newmark, self.system.layout
        a0, a2, a3, h = c.a0, c.a2, c.a3, c.h
        u, du, ddu = lay.u, lay.du, lay.ddu

        def matvec(A, b):
            return A @ b if single else np.matmul(A, b[..., None])[..., 0]

        cur = xs[ks[0] - 1]
        for j, k in enumerate(ks):
            Q = Qk[j] if damped_tyres else Qk[0]
            u1 = matvec(X[j], F[j] + matvec(Q, cur))
            nxt = xs[k]
            nxt[..., u] = u1
            dd1 = nxt[..., ddu]
            np.subtract(u1, cur[..., u], out=dd1)
            dd1 *= a0
            dd1 -= a2 * cur[..., du] + a3 * cur[..., ddu]
            nxt[..., du] = cur[..., du] + h * (cur[..., ddu] + dd1)
            cur = nxt

    def record(self, recording: Recording) -> dict:
        s, lay = self.system, self.system.layout
        p = s.passage
        x = self.history()
        q, v, dq, dv = x[..., lay.q], x[..., lay.v], x[..., lay.dq], x[..., lay.dv]
        ddq, ddv = x[..., lay.ddq], x[..., lay.ddv]
        ps, A, wh = p.station_phi, s.vehicle.contact_dof, s.wheels
        delta = v @ A.T - np.einsum("bkm,kwm->bkw", q, p.phi) + p.road_r
        ddelta = dv @ A.T - np.einsum("bkm,kwm->bkw", dq, p.phi) + p.road_dr
        rec = {
            "disp": q @ ps.T,
            "vel": dq @ ps.T,
            "acc": ddq @ ps.T,
            "contact": (wh.static_load_N[:, None] + wh.k_c[:, None] * delta
                        + wh.c_c[:, None] * ddelta),
        }
        if p.station_moment is not None:
            rec["moment"] = q @ p.station_moment.T
        if recording.vehicle:
            rec.update(v=v.copy(), dv=dv.copy(), ddv=ddv.copy())
        if recording.modal:
            rec["q"] = q.copy()
        return rec
