"""Trucks of the independent test-data generator, integrated with scipy's DOP853.

Written from the equations of motion, not from :mod:`fe_update.vbi.vehicles` (the models the
identification fits), so that records made with them do not share the identifier's vehicle
code. Conventions here: every displacement is positive UP and measured from the static
equilibrium on a level rigid road; pitch is positive nose-up, roll positive left side up;
lateral offsets are in the vehicle frame (left +).

Model-1 (two independent axle units): DOFs ``(z_s_front, z_u_front, z_s_rear, z_u_rear)``,

    m_s z_s'' = -k_s (z_s - z_u) - c_s (z_s' - z_u')
    m_u z_u'' =  k_s (z_s - z_u) + c_s (z_s' - z_u') + k_t (G - z_u)

with ``G(t)`` the ground under the axle (road + deck, up +; each axle stands on both wheel
tracks, half its load on each). Model-3 (full truck with roll): DOFs ``(z_c, theta, phi,
z_u_fl, z_u_fr, z_u_rl, z_u_rr)``; the body point above corner c is
``z_c + xi_c theta + eta_c phi`` (xi_c: ahead of the centre of gravity, eta_c: left +), and each
corner's suspension and tyre act as in Model-1. The tyre force on the ground (compression +)
is ``F = P + k_t (G - z_u)``, ``P`` the static wheel load from the statically indeterminate
equilibrium under gravity. Contact is bilateral (a force <= 0 is reported by the caller).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from fe_update.conventions import GRAVITY_M_S2

MODEL3_CORNERS = ("front_left", "front_right", "rear_left", "rear_right")


@dataclass(frozen=True)
class Truck:
    """A linear truck: n DOFs, n_w wheels.

    M, C, K : (n, n) mass, suspension damping and stiffness (no tyres); A : (n_w, n) the DOF
    on each tyre; k_t : (n_w,) tyre stiffness N/m; weight : (n,) gravity force on each DOF
    (N, down, for the static loads); wheel_offset_m : (n_w,) behind the front axle;
    point_y_m : (n_w, n_points) lateral offsets of each wheel's contact points (vehicle
    frame, left +), each carrying 1/n_points of the wheel's force; point_track : (n_w,
    n_points) road track under each point (0 left, 1 right, vehicle frame).
    """

    kind: str
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    A: np.ndarray
    k_t: np.ndarray
    weight: np.ndarray
    wheel_offset_m: np.ndarray
    point_y_m: np.ndarray
    point_track: np.ndarray
    wheel_names: tuple[str, ...]

    @property
    def n_wheels(self) -> int:
        return int(self.A.shape[0])

    @property
    def static_load_N(self) -> np.ndarray:
        """(n_w,) static wheel loads (compression +): ``K_t z = -weight`` with
        ``K_t = K + A^T k_t A``, then ``P = -k_t A z`` (tyres compressed by the weight)."""
        kt = self.K + self.A.T @ np.diag(self.k_t) @ self.A
        z = np.linalg.solve(kt, -self.weight)
        return -self.k_t * (self.A @ z)


def _quarter_blocks(ms, mu, ks, cs):
    """(M, C, K) of one axle unit, DOFs (z_s, z_u)."""
    e = np.array([1.0, -1.0])
    return np.diag([ms, mu]), cs * np.outer(e, e), ks * np.outer(e, e)


def model1_truck(p: dict) -> Truck:
    """Model-1 from the vehicle-file keys (``front_sprung_mass_kg`` ...; tyre damping must be
    0 or absent)."""
    M, C, K = np.zeros((4, 4)), np.zeros((4, 4)), np.zeros((4, 4))
    for j, axle in enumerate(("front", "rear")):
        blocks = _quarter_blocks(p[f"{axle}_sprung_mass_kg"], p[f"{axle}_unsprung_mass_kg"],
                                 p[f"{axle}_suspension_N_m"],
                                 p[f"{axle}_suspension_damping_Ns_m"])
        sl = slice(2 * j, 2 * j + 2)
        for big, small in zip((M, C, K), blocks):
            big[sl, sl] = small
    half = 0.5 * float(p.get("track_width_m", 0.0))
    return Truck("model1", M, C, K, np.array([[0, 1.0, 0, 0], [0, 0, 0, 1.0]]),
                 np.array([p["front_tyre_N_m"], p["rear_tyre_N_m"]], float),
                 GRAVITY_M_S2 * np.diag(M), np.array([0.0, float(p["axle_spacing_m"])]),
                 np.array([[half, -half]] * 2), np.array([[0, 1]] * 2), ("front", "rear"))


def model3_truck(p: dict) -> Truck:
    """Model-3 (rigid body bounce, pitch, roll; four corners) from the vehicle-file keys."""
    a1, spacing = float(p["front_axle_to_cg_m"]), float(p["axle_spacing_m"])
    half = 0.5 * float(p["track_width_m"])
    xi = {"front": a1, "rear": a1 - spacing}
    eta = {"left": half, "right": -half}
    M = np.zeros((7, 7))
    M[0, 0], M[1, 1], M[2, 2] = (p["sprung_mass_kg"], p["pitch_inertia_kg_m2"],
                                 p["roll_inertia_kg_m2"])
    C, K = np.zeros((7, 7)), np.zeros((7, 7))
    for j, c in enumerate(MODEL3_CORNERS):
        axle, side = c.split("_")
        M[3 + j, 3 + j] = p[f"{c}_unsprung_mass_kg"]
        e = np.zeros(7)
        e[:3] = (1.0, xi[axle], eta[side])
        e[3 + j] = -1.0  # suspension elongation = body point - unsprung mass
        K += p[f"{c}_suspension_N_m"] * np.outer(e, e)
        C += p[f"{c}_suspension_damping_Ns_m"] * np.outer(e, e)
    A = np.zeros((4, 7))
    A[np.arange(4), 3 + np.arange(4)] = 1.0
    weight = GRAVITY_M_S2 * np.diag(M) * np.array([1.0, 0, 0, 1, 1, 1, 1])
    return Truck("model3", M, C, K, A,
                 np.array([p[f"{c}_tyre_N_m"] for c in MODEL3_CORNERS], float), weight,
                 np.array([0.0, 0.0, spacing, spacing]),
                 np.array([[eta[c.split("_")[1]]] for c in MODEL3_CORNERS]),
                 np.array([[0], [1], [0], [1]]), MODEL3_CORNERS)


TRUCKS = {"model1": model1_truck, "model3": model3_truck}


def truck_from_keys(params: dict) -> Truck:
    """A :class:`Truck` from a dict with ``type`` (model1 | model3) and the vehicle keys."""
    kw = dict(params)
    kind = kw.pop("type")
    if any(float(v) != 0.0 for k, v in kw.items() if "tyre_damping" in k):
        raise ValueError("the independent truck has no tyre damping; remove *_tyre_damping_*")
    return TRUCKS[kind](kw)


def integrate_truck(truck: Truck, time_s: np.ndarray, ground_m: np.ndarray,
                    rtol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Ride the truck over a prescribed ground under its wheels (DOP853, Hairer et al.).

    time_s (n_t,) uniform grid; ground_m (n_t, n_w) elevation (up +) under each wheel at
    those times (road + deck), interpolated between them by a cubic spline. The truck starts
    at rest in static equilibrium on the ground at time_s[0]. Returns the DOF history
    (n_t, n) m and the tyre forces (n_t, n_w) N (compression +).
    """
    spline = CubicSpline(time_s, ground_m, axis=0)
    kt_a = truck.A.T * truck.k_t  # (n, n_w)
    k_total = truck.K + kt_a @ truck.A
    m_inv = np.linalg.inv(truck.M)
    n = truck.M.shape[0]

    def rhs(t, y):
        z, dz = y[:n], y[n:]
        force = kt_a @ spline(t) - k_total @ z - truck.C @ dz
        return np.concatenate([dz, m_inv @ force])

    z0 = np.linalg.solve(k_total, kt_a @ ground_m[0])
    dt = float(time_s[1] - time_s[0])
    sol = solve_ivp(rhs, (time_s[0], time_s[-1]), np.concatenate([z0, np.zeros(n)]),
                    method="DOP853", t_eval=time_s, rtol=rtol, atol=1e-12, max_step=dt)
    if not sol.success:
        raise RuntimeError(f"truck integration failed: {sol.message}")
    z = sol.y[:n].T
    force = truck.static_load_N + truck.k_t * (ground_m - z @ truck.A.T)
    return z, force
