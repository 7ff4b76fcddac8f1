"""Vehicle models as batched matrices (batch axis first: one parameter set per sample/particle).

Every vehicle is a linear system of ``nv`` DOFs, all measured from static equilibrium on a
level rigid road and positive DOWNWARD (rotations: pitch positive nose-down, roll positive
left side down). Its wheels couple to the deck through contact springs (tyres; for the single
sprung mass the suspension itself): for wheel ``w`` the contact compression is

    delta_w = a_w . v  -  w_deck(x_w, t)  +  r(x_w)              (r: road elevation, up +)

and the contact force (compression +) is ``F_w = P_w + k_w delta_w + c_w d(delta_w)/dt`` with
``P_w`` the static wheel load. ``a_w`` selects the DOF that carries the tyre (the unsprung
mass). The matrices ``M, C, K`` below EXCLUDE the contact springs; the solver adds
``sum_w k_w a_w a_w^T`` etc. The vehicle therefore starts in static equilibrium with v = 0.

Models (the seed thesis' Models 1-3, plus the two classic reference cases):
- ``moving_forces``: constant axle loads, no DOF.
- ``sprung_mass``: one mass on one spring-damper (Yang & Yau 1997), no unsprung mass.
- ``model1``: two independent axle units (quarter-car per axle): sprung mass on suspension
  spring/damper over unsprung mass on tyre. DOFs (z_s_front, z_u_front, z_s_rear, z_u_rear).
- ``model2``: half car with a flexible body: bounce, pitch and ``body_modes`` free-free
  Euler-Bernoulli bending modes of a uniform body beam (length, EI, mass per length), with the
  suspensions attached at the axles; generalised masses are 1 (mass-normalised body modes), the
  generalised force in body mode k is ``Qv_k = sum_i psi_k(xi_i) F_susp_i``. DOFs (z_c, theta,
  eta_1..eta_nb, z_u_front, z_u_rear).
- ``model3``: full car: rigid body bounce, pitch, roll; four suspensions, four unsprung masses,
  four tyres on the two wheel tracks. DOFs (z_c, theta, phi, z_u_fl, z_u_fr, z_u_rl, z_u_rr).

Each wheel touches the deck at two lateral points (weights 1/2 each): a planar vehicle's axle
spreads its force over both wheel tracks ``lane_y +- track/2`` (spec: half on each track); a
model3 wheel has both points on its own track. Lateral offsets are in the vehicle frame
(+ = vehicle's left); the solver multiplies them by the travel direction.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from fe_update.conventions import GRAVITY_M_S2
from fe_update.errors import InputError

#: identification aliases (project convention): kv<side><axle>, side 1 right / 2 left,
#: axle 1 front / 2 rear; Model-1 kv1 front, kv2 rear.
PARAMETER_ALIASES = {
    "model1": {
        "kv1": "front_suspension_N_m",
        "kv2": "rear_suspension_N_m",
        "cv1": "front_suspension_damping_Ns_m",
        "cv2": "rear_suspension_damping_Ns_m",
        "kt1": "front_tyre_N_m",
        "kt2": "rear_tyre_N_m",
        "mv1": "front_sprung_mass_kg",
        "mv2": "rear_sprung_mass_kg",
    },
    "model3": {
        "kv11": "front_right_suspension_N_m",
        "kv21": "front_left_suspension_N_m",
        "kv12": "rear_right_suspension_N_m",
        "kv22": "rear_left_suspension_N_m",
        "cv11": "front_right_suspension_damping_Ns_m",
        "cv21": "front_left_suspension_damping_Ns_m",
        "cv12": "rear_right_suspension_damping_Ns_m",
        "cv22": "rear_left_suspension_damping_Ns_m",
    },
}

FREE_FREE_BETA_L = np.array(
    [
        4.730040744862704,
        7.853204624095838,
        10.995607838001671,
        14.137165491257464,
        17.278759657399480,
    ]
)


@dataclass(frozen=True)
class VehicleModel:
    """Batched linear vehicle. Shapes: n_batch samples, nv DOFs, n_wheels contacts.

    M, C, K : (n_batch, nv, nv) internal matrices (no contact springs), kg, N s/m, N/m.
    contact_dof : (n_wheels, nv) the vector a_w of each wheel.
    contact_k_N_m, contact_c_Ns_m : (n_batch, n_wheels) contact spring / damper.
    static_load_N : (n_batch, n_wheels) static wheel loads (compression +).
    wheel_offset_m : (n_wheels,) distance behind the front axle (m, >= 0).
    wheel_y_m : (n_wheels, 2) lateral offsets of the two contact points (vehicle frame, left +).
    wheel_track : (n_wheels, 2) road track of each point (0 left, 1 right).
    """

    kind: str
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    contact_dof: np.ndarray
    contact_k_N_m: np.ndarray
    contact_c_Ns_m: np.ndarray
    static_load_N: np.ndarray
    wheel_offset_m: np.ndarray
    wheel_y_m: np.ndarray
    wheel_track: np.ndarray
    wheel_names: tuple[str, ...]
    dof_names: tuple[str, ...]

    @property
    def n_batch(self) -> int:
        return int(self.static_load_N.shape[0])

    @property
    def n_dof(self) -> int:
        return int(self.M.shape[-1])

    @property
    def n_wheels(self) -> int:
        return int(self.wheel_offset_m.shape[0])

    @property
    def length_m(self) -> float:
        """Front-to-rear wheel distance (m)."""
        return float(self.wheel_offset_m.max())

    def take(self, indices) -> VehicleModel:
        """The selected batch members (particle resampling, sample subsets)."""
        i = np.asarray(indices)
        return replace(self, M=self.M[i], C=self.C[i], K=self.K[i],
                       contact_k_N_m=self.contact_k_N_m[i], contact_c_Ns_m=self.contact_c_Ns_m[i],
                       static_load_N=self.static_load_N[i])


def _batch(**params):
    """Broadcast scalar/array parameters to a common (n_batch,) float shape; check > 0 / >= 0."""
    arrays = {k: np.atleast_1d(np.asarray(v, float)) for k, v in params.items()}
    try:
        shaped = np.broadcast_arrays(*arrays.values())
    except ValueError as exc:
        sizes = {k: a.shape for k, a in arrays.items()}
        raise InputError(
            f"vehicle parameters must be scalars or equal-length arrays; got shapes {sizes}"
        ) from exc
    out = dict(zip(arrays, (np.array(s, float).ravel() for s in shaped)))
    for k, a in out.items():
        if not np.all(np.isfinite(a)):
            raise InputError(f"vehicle.{k} = {a}: expected finite numbers")
        bad = a < 0 if ("damping" in k or k.endswith("Ns_m")) else a <= 0
        if np.any(bad):
            need = ">= 0" if ("damping" in k or k.endswith("Ns_m")) else "> 0"
            raise InputError(f"vehicle.{k} = {a[bad][0]}: expected {need}")
    return out


def _spring(n_batch, nv, pairs):
    """Sum of k e e^T over springs: pairs [(k (n_batch,), e (nv,))] -> (n_batch, nv, nv)."""
    out = np.zeros((n_batch, nv, nv))
    for k, e in pairs:
        out += k[:, None, None] * np.outer(e, e)[None]
    return out


def _static_loads(M, K, A, kc, translational):
    """Static contact forces (n_batch, n_wheels) N from gravity on the translational DOFs.

    Solves (K + A^T diag(kc) A) v_s = g m_i t_i (t: 1 on translational DOFs, whose mass is the
    diagonal of M; rotations are about the centre of gravity and body modes are orthogonal to
    the rigid modes, so they carry no gravity), then P_w = kc_w (A v_s)_w.
    """
    Kt = K + np.einsum("bw,wi,wj->bij", kc, A, A)
    weight = GRAVITY_M_S2 * np.einsum("bii->bi", M) * translational
    v_s = np.linalg.solve(Kt, weight[..., None])[..., 0]
    return kc * np.einsum("wi,bi->bw", A, v_s)


def moving_forces(loads_N, offsets_m=(0.0,), track_width_m: float = 0.0) -> VehicleModel:
    """Constant moving axle loads. loads_N (n_batch, n_axles) or (n_axles,) N, downward.

    offsets_m (n_axles,) distance of each axle behind the first (m).
    """
    P = np.atleast_2d(np.asarray(loads_N, float))
    off = np.asarray(offsets_m, float)
    if P.shape[1] != off.size:
        raise InputError(f"moving force: {P.shape[1]} loads but {off.size} axle offsets")
    n_b, n_w = P.shape
    empty = np.zeros((n_b, 0, 0))
    wheels = _planar_wheels(off, track_width_m, [f"axle{i + 1}" for i in range(n_w)])
    return VehicleModel(
        kind="moving_force", M=empty, C=empty, K=empty, contact_dof=np.zeros((n_w, 0)),
        contact_k_N_m=np.zeros((n_b, n_w)), contact_c_Ns_m=np.zeros((n_b, n_w)),
        static_load_N=P, dof_names=(), **wheels._asdict(),
    )


class _Wheels(NamedTuple):
    """The wheel geometry fields of a VehicleModel (see there)."""

    wheel_offset_m: np.ndarray
    wheel_y_m: np.ndarray
    wheel_track: np.ndarray
    wheel_names: tuple[str, ...]


def _wheels(offsets, wheel_y, wheel_track, names) -> _Wheels:
    return _Wheels(np.asarray(offsets, float), np.asarray(wheel_y, float),
                   np.asarray(wheel_track, int), tuple(names))


def _planar_wheels(offsets, track_width_m: float, names) -> _Wheels:
    """Axles of a planar vehicle: each spreads its force over both wheel tracks."""
    n_w = len(names)
    return _wheels(offsets, _planar_y(n_w, track_width_m), _planar_track(n_w), names)


def _planar_y(n_w, track_width_m):
    return np.tile([0.5 * track_width_m, -0.5 * track_width_m], (n_w, 1))


def _planar_track(n_w):
    return np.tile([0, 1], (n_w, 1))


def _finish(kind: str, matrices, contact, wheels: _Wheels, dof_names, translational
            ) -> VehicleModel:
    """The VehicleModel of internal matrices (M, C, K), contact (A, kc, cc) and wheels, its
    static wheel loads from gravity on the translational DOFs (:func:`_static_loads`)."""
    M, C, K = matrices
    A, kc, cc = contact
    return VehicleModel(
        kind=kind, M=M, C=C, K=K, contact_dof=A, contact_k_N_m=kc, contact_c_Ns_m=cc,
        static_load_N=_static_loads(M, K, A, kc, translational), dof_names=tuple(dof_names),
        **wheels._asdict(),
    )


def sprung_mass(mass_kg, stiffness_N_m, damping_Ns_m=0.0, track_width_m: float = 0.0):
    """Single sprung mass on a spring-damper touching the deck (Yang & Yau 1997). nv = 1."""
    p = _batch(mass_kg=mass_kg, stiffness_N_m=stiffness_N_m, damping_Ns_m=damping_Ns_m)
    n_b = p["mass_kg"].size
    M = p["mass_kg"][:, None, None].copy()
    zero = np.zeros((n_b, 1, 1))
    contact = (np.ones((1, 1)), p["stiffness_N_m"][:, None], p["damping_Ns_m"][:, None])
    return _finish("sprung_mass", (M, zero, zero), contact,
                   _planar_wheels([0.0], track_width_m, ["axle1"]), ["z_mass"], np.array([1.0]))


def model1(
    *,
    front_sprung_mass_kg, front_unsprung_mass_kg, front_suspension_N_m,
    front_suspension_damping_Ns_m, front_tyre_N_m,
    rear_sprung_mass_kg, rear_unsprung_mass_kg, rear_suspension_N_m,
    rear_suspension_damping_Ns_m, rear_tyre_N_m,
    axle_spacing_m, track_width_m=0.0, front_tyre_damping_Ns_m=0.0, rear_tyre_damping_Ns_m=0.0,
) -> VehicleModel:
    """Model-1: two axle units (sprung on suspension over unsprung on tyre). nv = 4.

    Every parameter may be a scalar or a (n_batch,) array (per-particle parameters);
    axle_spacing_m and track_width_m are common scalars.
    """
    p = _batch(
        front_sprung_mass_kg=front_sprung_mass_kg, front_unsprung_mass_kg=front_unsprung_mass_kg,
        front_suspension_N_m=front_suspension_N_m,
        front_suspension_damping_Ns_m=front_suspension_damping_Ns_m, front_tyre_N_m=front_tyre_N_m,
        rear_sprung_mass_kg=rear_sprung_mass_kg, rear_unsprung_mass_kg=rear_unsprung_mass_kg,
        rear_suspension_N_m=rear_suspension_N_m,
        rear_suspension_damping_Ns_m=rear_suspension_damping_Ns_m, rear_tyre_N_m=rear_tyre_N_m,
        front_tyre_damping_Ns_m=front_tyre_damping_Ns_m,
        rear_tyre_damping_Ns_m=rear_tyre_damping_Ns_m,
    )
    _check_geometry(axle_spacing_m=axle_spacing_m, track_width_m=track_width_m)
    M, C, K = _model1_matrices(p)
    A = np.array([[0, 1.0, 0, 0], [0, 0, 0, 1.0]])
    kc, cc = _tyres(p, ("front", "rear"))
    wheels = _planar_wheels([0.0, float(axle_spacing_m)], track_width_m, ["front", "rear"])
    return _finish("model1", (M, C, K), (A, kc, cc), wheels,
                   ["z_sprung_front", "z_unsprung_front", "z_sprung_rear", "z_unsprung_rear"],
                   np.ones(4))


def _model1_matrices(p: dict):
    """M, C, K (n_batch, 4, 4) of Model-1, DOFs (z_s_front, z_u_front, z_s_rear, z_u_rear)."""
    n_b = p["front_tyre_N_m"].size
    M = np.zeros((n_b, 4, 4))
    M[:, 0, 0] = p["front_sprung_mass_kg"]
    M[:, 1, 1] = p["front_unsprung_mass_kg"]
    M[:, 2, 2] = p["rear_sprung_mass_kg"]
    M[:, 3, 3] = p["rear_unsprung_mass_kg"]
    ef, er = np.array([1.0, -1, 0, 0]), np.array([0, 0, 1.0, -1])
    K = _spring(n_b, 4, [(p["front_suspension_N_m"], ef), (p["rear_suspension_N_m"], er)])
    C = _spring(
        n_b, 4, [(p["front_suspension_damping_Ns_m"], ef), (p["rear_suspension_damping_Ns_m"], er)]
    )
    return M, C, K


def _tyres(p: dict, wheels) -> tuple[np.ndarray, np.ndarray]:
    """Contact stiffness and damping (n_batch, n_wheels) from ``<wheel>_tyre_N_m`` and
    ``<wheel>_tyre_damping_Ns_m``."""
    kc = np.stack([p[f"{w}_tyre_N_m"] for w in wheels], 1)
    cc = np.stack([p[f"{w}_tyre_damping_Ns_m"] for w in wheels], 1)
    return kc, cc


def _add_suspensions(K, C, p: dict, corners, E) -> None:
    """Add the suspension springs and dampers ``<corner>_suspension_N_m`` / ``_damping_Ns_m``
    acting on the elongations E (n_batch, n_susp, nv) to K and C (n_batch, nv, nv)."""
    ks = np.stack([p[f"{c}_suspension_N_m"] for c in corners], 1)
    cs = np.stack([p[f"{c}_suspension_damping_Ns_m"] for c in corners], 1)
    K += np.einsum("bs,bsi,bsj->bij", ks, E, E)
    C += np.einsum("bs,bsi,bsj->bij", cs, E, E)


def _add_body_modes(M, K, C, E, first: int, xi, body_length_m: float, nb: int, p: dict):
    """Flexible body: nb mass-normalised free-free modes of a uniform body beam (body_mass_kg_m,
    body_EI_Nm2, body_damping_ratio in p) as DOFs first..first+nb, attached at the body
    positions xi (n_susp,) m from its front end: unit generalised masses, omega_k^2 and
    2 zeta omega_k on the diagonals, mode ordinates in the suspension kinematics E."""
    mb = p["body_mass_kg_m"]
    # shapes for unit mass per length; mass normalisation scales them by 1/sqrt(m_b)
    psi1, beta = free_free_modes(xi, body_length_m, nb, 1.0)
    E[:, :, first : first + nb] = psi1.T[None] / np.sqrt(mb)[:, None, None]
    w = beta[None] ** 2 * np.sqrt(p["body_EI_Nm2"] / mb)[:, None]  # (n_b, nb)
    diag = first + np.arange(nb)
    M[:, diag, diag] = 1.0
    K[:, diag, diag] = w**2
    C[:, diag, diag] = 2 * p["body_damping_ratio"][:, None] * w


def _check_geometry(**values):
    for k, v in values.items():
        if not np.isscalar(v) and np.ndim(v) != 0:
            raise InputError(f"vehicle.{k} must be one number common to the batch; got {v}")
        if not np.isfinite(float(v)) or float(v) < 0:
            raise InputError(f"vehicle.{k} = {v}: expected a finite number >= 0")


def free_free_modes(xi_m, length_m: float, n_modes: int, mass_kg_m: float):
    """Mass-normalised free-free Euler-Bernoulli beam bending modes (Blevins, Table 8-1).

    xi_m (n,) positions from one end (m). Returns psi (n_modes, n) with int m psi^2 = 1 and
    beta (n_modes,) (1/m): omega_k = beta_k^2 sqrt(EI/m).
    """
    if n_modes > FREE_FREE_BETA_L.size:
        raise InputError(
            f"vehicle.body_modes = {n_modes}: expected at most {FREE_FREE_BETA_L.size}"
        )
    beta = FREE_FREE_BETA_L[:n_modes] / length_m

    def shape(s):
        b = beta[:, None] * s[None, :]
        bl = beta[:, None] * length_m
        sig = (np.cosh(bl) - np.cos(bl)) / (np.sinh(bl) - np.sin(bl))
        return np.cosh(b) + np.cos(b) - sig * (np.sinh(b) + np.sin(b))

    # int_0^L phi^2 = L for this standard form (Blevins); normalise by quadrature for safety
    grid = np.linspace(0.0, length_m, 4001)
    norm = np.sqrt(mass_kg_m * np.trapezoid(shape(grid) ** 2, grid, axis=1))
    return shape(np.asarray(xi_m, float)) / norm[:, None], beta


def model2(
    *,
    body_length_m, body_mass_kg_m, body_EI_Nm2, body_modes=2, body_damping_ratio=0.0,
    front_axle_from_body_front_m, axle_spacing_m,
    front_unsprung_mass_kg, front_suspension_N_m, front_suspension_damping_Ns_m, front_tyre_N_m,
    rear_unsprung_mass_kg, rear_suspension_N_m, rear_suspension_damping_Ns_m, rear_tyre_N_m,
    track_width_m=0.0, front_tyre_damping_Ns_m=0.0, rear_tyre_damping_Ns_m=0.0,
) -> VehicleModel:
    """Model-2: half car with a flexible uniform body beam. nv = 2 + body_modes + 2.

    Body: uniform free-free beam, mass m_b L_b at its centre, pitch inertia m_b L_b^3 / 12.
    Suspensions attach at xi_f = front_axle_from_body_front_m and xi_r = xi_f + axle_spacing_m
    from the body's front end. Geometry keys and body_modes are common scalars.
    """
    p = _batch(
        body_mass_kg_m=body_mass_kg_m, body_EI_Nm2=body_EI_Nm2,
        front_unsprung_mass_kg=front_unsprung_mass_kg, front_suspension_N_m=front_suspension_N_m,
        front_suspension_damping_Ns_m=front_suspension_damping_Ns_m, front_tyre_N_m=front_tyre_N_m,
        rear_unsprung_mass_kg=rear_unsprung_mass_kg, rear_suspension_N_m=rear_suspension_N_m,
        rear_suspension_damping_Ns_m=rear_suspension_damping_Ns_m, rear_tyre_N_m=rear_tyre_N_m,
        front_tyre_damping_Ns_m=front_tyre_damping_Ns_m,
        rear_tyre_damping_Ns_m=rear_tyre_damping_Ns_m, body_damping_ratio=body_damping_ratio,
    )
    _check_geometry(
        body_length_m=body_length_m,
        axle_spacing_m=axle_spacing_m,
        front_axle_from_body_front_m=front_axle_from_body_front_m,
        track_width_m=track_width_m,
    )
    Lb = float(body_length_m)
    xi = np.array([front_axle_from_body_front_m, front_axle_from_body_front_m + axle_spacing_m])
    if xi[1] > Lb:
        raise InputError(
            f"vehicle: rear axle at {xi[1]} m from the body front is beyond body_length_m = {Lb}"
        )
    M, C, K = _model2_matrices(p, Lb, xi, int(body_modes))
    nv = M.shape[-1]
    A = np.zeros((2, nv))
    A[0, nv - 2] = A[1, nv - 1] = 1.0
    kc, cc = _tyres(p, ("front", "rear"))
    trans = np.zeros(nv)
    trans[[0, nv - 2, nv - 1]] = 1.0
    dofs = (
        ["z_body", "pitch"]
        + [f"body_mode_{k + 1}" for k in range(nv - 4)]
        + ["z_unsprung_front", "z_unsprung_rear"]
    )
    wheels = _planar_wheels([0.0, float(axle_spacing_m)], track_width_m, ["front", "rear"])
    return _finish("model2", (M, C, K), (A, kc, cc), wheels, dofs, trans)


def _model2_matrices(p: dict, Lb: float, xi: np.ndarray, nb: int):
    """M, C, K (n_batch, nv, nv) of Model-2, DOFs (z_c, theta, eta_1..eta_nb, z_u_front,
    z_u_rear): body of length Lb (m), suspensions at xi (2,) m from the body's front end."""
    n_b = p["front_tyre_N_m"].size
    nv = 2 + nb + 2
    mb = p["body_mass_kg_m"]
    M = np.zeros((n_b, nv, nv))
    M[:, 0, 0] = mb * Lb
    M[:, 1, 1] = mb * Lb**3 / 12.0
    K = np.zeros((n_b, nv, nv))
    C = np.zeros((n_b, nv, nv))
    E = np.zeros((n_b, 2, nv))  # attachment kinematics per batch (body modes depend on m_b)
    E[:, :, 0] = 1.0
    E[:, :, 1] = Lb / 2.0 - xi  # distance ahead of the centre of gravity
    if nb:
        _add_body_modes(M, K, C, E, 2, xi, Lb, nb, p)
    E[:, 0, nv - 2] = -1.0
    E[:, 1, nv - 1] = -1.0
    M[:, nv - 2, nv - 2] = p["front_unsprung_mass_kg"]
    M[:, nv - 1, nv - 1] = p["rear_unsprung_mass_kg"]
    _add_suspensions(K, C, p, ("front", "rear"), E)
    return M, C, K


MODEL3_CORNERS = ("front_left", "front_right", "rear_left", "rear_right")


def model3(
    *,
    sprung_mass_kg, pitch_inertia_kg_m2, roll_inertia_kg_m2,
    front_axle_to_cg_m, axle_spacing_m, track_width_m,
    body_modes=0, body_length_m=None, body_mass_kg_m=None, body_EI_Nm2=None,
    body_damping_ratio=0.0, front_axle_from_body_front_m=None,
    **corner_params,
) -> VehicleModel:
    """Model-3: full car with roll. nv = 3 + 4 (+ body_modes).

    Optional body flexibility: ``body_modes`` free-free bending modes of a uniform body beam
    (body_length_m, body_mass_kg_m, body_EI_Nm2, body_damping_ratio) with the front axle
    front_axle_from_body_front_m behind the body's front end; the modes are superposed on the
    given rigid-body bounce/pitch/roll properties (mass-normalised, generalised force
    ``Qv_k = sum_i psi_k(xi_i) F_susp_i``). Their DOFs come after the four unsprung masses, so
    the rigid layout is unchanged.

    corner_params: for each corner in front_left, front_right, rear_left, rear_right:
    ``<corner>_unsprung_mass_kg``, ``<corner>_suspension_N_m``,
    ``<corner>_suspension_damping_Ns_m``, ``<corner>_tyre_N_m`` and optionally
    ``<corner>_tyre_damping_Ns_m`` (default 0). Geometry: the front axle is
    front_axle_to_cg_m ahead of the centre of gravity, the rear axle axle_spacing_m behind the
    front; wheels at +-track_width_m/2 (left +).
    """
    cp = _model3_corner_params(corner_params)
    nb = int(body_modes)
    if nb > 0:
        if None in (body_length_m, body_mass_kg_m, body_EI_Nm2, front_axle_from_body_front_m):
            raise InputError("vehicle.body_modes > 0 needs body_length_m, body_mass_kg_m, "
                             "body_EI_Nm2 and front_axle_from_body_front_m")
        cp.update(body_mass_kg_m=body_mass_kg_m, body_EI_Nm2=body_EI_Nm2,
                  body_damping_ratio=body_damping_ratio)
    p = _batch(sprung_mass_kg=sprung_mass_kg, pitch_inertia_kg_m2=pitch_inertia_kg_m2,
               roll_inertia_kg_m2=roll_inertia_kg_m2, **cp)
    _check_geometry(front_axle_to_cg_m=front_axle_to_cg_m, axle_spacing_m=axle_spacing_m,
                    track_width_m=track_width_m)
    ys = {"left": 0.5 * float(track_width_m), "right": -0.5 * float(track_width_m)}
    M, C, K, E = _model3_rigid(p, float(front_axle_to_cg_m), float(axle_spacing_m), ys, nb)
    if nb:
        _check_geometry(body_length_m=body_length_m,
                        front_axle_from_body_front_m=front_axle_from_body_front_m)
        xf = float(front_axle_from_body_front_m)
        xi = np.array([xf, xf, xf + float(axle_spacing_m), xf + float(axle_spacing_m)])
        if xi[-1] > float(body_length_m):
            raise InputError(f"vehicle: rear axle at {xi[-1]} m from the body front is beyond "
                             f"body_length_m = {body_length_m}")
        _add_body_modes(M, K, C, E, 7, xi, float(body_length_m), nb, p)
    _add_suspensions(K, C, p, MODEL3_CORNERS, E)
    A = np.zeros((4, 7 + nb))
    A[np.arange(4), 3 + np.arange(4)] = 1.0
    kc, cc = _tyres(p, MODEL3_CORNERS)
    off = [0.0, 0.0, float(axle_spacing_m), float(axle_spacing_m)]
    wy = [[ys[c.split("_")[1]]] * 2 for c in MODEL3_CORNERS]
    wt = [[0, 0], [1, 1], [0, 0], [1, 1]]
    trans = np.concatenate([[1.0, 0, 0, 1, 1, 1, 1], np.zeros(nb)])
    dofs = (["z_body", "pitch", "roll"] + [f"z_unsprung_{c}" for c in MODEL3_CORNERS]
            + [f"body_mode_{k + 1}" for k in range(nb)])
    return _finish("model3", (M, C, K), (A, kc, cc), _wheels(off, wy, wt, MODEL3_CORNERS), dofs,
                   trans)


def _model3_corner_params(corner_params: dict) -> dict:
    """The four corners' parameters, checked (unknown or missing keys are one-line errors),
    tyre damping defaulting to 0."""
    names = [
        "unsprung_mass_kg",
        "suspension_N_m",
        "suspension_damping_Ns_m",
        "tyre_N_m",
        "tyre_damping_Ns_m",
    ]
    allowed = {f"{c}_{n}" for c in MODEL3_CORNERS for n in names}
    unknown = sorted(set(corner_params) - allowed)
    if unknown:
        raise InputError(
            f"vehicle.{unknown[0]}: unknown model3 key; expected "
            f"<corner>_<{'|'.join(names)}> with corner in {MODEL3_CORNERS}"
        )
    missing = sorted(k for k in allowed - set(corner_params) if "tyre_damping" not in k)
    if missing:
        raise InputError(f"vehicle.{missing[0]}: missing model3 key")
    return {k: corner_params.get(k, 0.0) for k in sorted(allowed)}


def _model3_rigid(p: dict, front_axle_to_cg_m: float, axle_spacing_m: float, ys: dict,
                  nb: int):
    """Rigid-body and unsprung masses of Model-3 in M, zero C and K (n_batch, nv, nv) and the
    suspension elongation kinematics E (n_batch, 4, nv), nv = 7 + nb."""
    n_b = p["sprung_mass_kg"].size
    nv = 7 + nb
    M = np.zeros((n_b, nv, nv))
    M[:, 0, 0], M[:, 1, 1], M[:, 2, 2] = (
        p["sprung_mass_kg"],
        p["pitch_inertia_kg_m2"],
        p["roll_inertia_kg_m2"],
    )
    xs = {"front": front_axle_to_cg_m, "rear": front_axle_to_cg_m - axle_spacing_m}
    E = np.zeros((n_b, 4, nv))  # suspension elongation kinematics per corner
    for j, c in enumerate(MODEL3_CORNERS):
        axle, side = c.split("_")
        M[:, 3 + j, 3 + j] = p[f"{c}_unsprung_mass_kg"]
        E[:, j, :3] = [1.0, xs[axle], ys[side]]
        E[:, j, 3 + j] = -1.0
    return M, np.zeros((n_b, nv, nv)), np.zeros((n_b, nv, nv)), E


def rigid_deck_frequencies_hz(vehicle: VehicleModel) -> np.ndarray:
    """Undamped natural frequencies (n_batch, nv) Hz of the vehicle on a rigid deck."""
    if vehicle.n_dof == 0:
        return np.zeros((vehicle.n_batch, 0))
    Kt = vehicle.K + np.einsum(
        "bw,wi,wj->bij", vehicle.contact_k_N_m, vehicle.contact_dof, vehicle.contact_dof
    )
    Linv = np.linalg.inv(np.linalg.cholesky(vehicle.M))
    lam = np.linalg.eigvalsh(Linv @ Kt @ np.swapaxes(Linv, 1, 2))
    return np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)


BUILDERS = {
    "moving_force": moving_forces,
    "sprung_mass": sprung_mass,
    "model1": model1,
    "model2": model2,
    "model3": model3,
}
