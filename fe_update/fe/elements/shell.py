"""Flat four-node shell element (MITC4 plate + membrane with drilling), batched over elements.

Formulation
-----------
* Bending/transverse shear: MITC4 of E. N. Dvorkin & K.-J. Bathe (1984), "A continuum
  mechanics based four-node shell element for general non-linear analysis", *Engineering
  Computations* 1, 77–88. Reissner–Mindlin kinematics with bilinear w, θx, θy; the covariant
  transverse shear strains are sampled at the edge midpoints (tying points (0, ±1) for e_ξz and
  (±1, 0) for e_ηz) and interpolated linearly across the element; 2×2 Gauss quadrature; shear
  correction factor 5/6.
* Membrane: bilinear isoparametric (Q4) with an independent drilling rotation θz tied to the
  continuum in-plane rotation ω = (∂v/∂x − ∂u/∂y)/2 by the penalty of T. J. R. Hughes &
  F. Brezzi (1989), "On drilling degrees of freedom", *Comput. Methods Appl. Mech. Engrg.* 72,
  105–121: energy ½·γ·∫(θz − ω)² dA with γ = G·t (Hughes–Brezzi recommend γ = G; OpenSees
  ShellMITC4 uses the membrane shear stiffness of the section, the same value), integrated with
  the full 2×2 rule. Constant-strain states with θz = ω are represented exactly, so the
  membrane patch test is unaffected; the term removes the singularity of rz in a flat shell.
* Mass: consistent, from the bilinear shape functions at 2×2 Gauss points. Translational
  mass per area m = ρ·t + added_mass_per_area on ux, uy, uz; rotary inertia ρ·t³/12 per area on
  θx, θy and, as a small drilling inertia, the same ρ·t³/12 on θz (an isotropic rotary block
  keeps M invariant under the local-to-global rotation; the added mass is taken at the
  mid-surface and carries no rotary inertia).

Local frame: origin at the corner centroid; normal n = normalize((x3 − x1) × (x4 − x2)) (the
mean plane of a warped quad); local x along the projection of (x2 + x3 − x1 − x4)/2 on that
plane; local y = n × x. Corners of a warped quad are projected onto the mean plane (no warping
correction): exact for flat elements; a warped element loses exact rigid-body rotations in
proportion to its warp, so meshes should be (near) flat, as a bridge deck is.

On parallelograms this element equals OpenSees ShellMITC4 exactly (membrane and drilling also
on distorted quads); on distorted quads OpenSees transforms the tied shear with the centre
Jacobian plus a B-bar correction, whereas here the Dvorkin–Bathe transformation with the
Jacobian at each Gauss point is used (both pass the patch tests; results differ by O(1e-4)).
"""

from __future__ import annotations

import numpy as np

from fe_update.fe.elements.frame import rotate_to_global, unit_rows

SHEAR_CORRECTION = 5.0 / 6.0
#: elements per batch in shell_matrices (bounds the temporaries; results do not depend on it)
CHUNK = 1024
_XI_NODES = np.array([-1.0, 1.0, 1.0, -1.0])
_ETA_NODES = np.array([-1.0, -1.0, 1.0, 1.0])
_G = 1.0 / np.sqrt(3.0)
_GAUSS = np.array([[-_G, -_G], [_G, -_G], [_G, _G], [-_G, _G]])
# local DOF offsets within a node: [u, v, w, θx, θy, θz]
_U, _V, _W, _RX, _RY, _RZ = range(6)


def bilinear_shape_functions(xi, eta) -> np.ndarray:
    """Bilinear quadrilateral shape functions.

    Parameters
    ----------
    xi, eta : (n_points,) natural coordinates in [−1, 1] (scalars allowed).

    Returns
    -------
    (n_points, 4) values N_a = (1 + ξ_a ξ)(1 + η_a η)/4 for corners a ordered
    (−1,−1), (1,−1), (1,1), (−1,1) (counter-clockwise).
    """
    xi = np.atleast_1d(np.asarray(xi, dtype=float))[:, None]
    eta = np.atleast_1d(np.asarray(eta, dtype=float))[:, None]
    return 0.25 * (1.0 + _XI_NODES * xi) * (1.0 + _ETA_NODES * eta)


def _shape_derivatives(xi, eta):
    """dN/dξ and dN/dη, each (n_points, 4)."""
    xi = np.atleast_1d(np.asarray(xi, dtype=float))[:, None]
    eta = np.atleast_1d(np.asarray(eta, dtype=float))[:, None]
    return (0.25 * _XI_NODES * (1.0 + _ETA_NODES * eta),
            0.25 * _ETA_NODES * (1.0 + _XI_NODES * xi))


def inverse_bilinear_map(xyz_quad, points, tol: float = 1e-12, max_iter: int = 30):
    """Natural coordinates of points inside bilinear quads (vectorised Newton iteration).

    Parameters
    ----------
    xyz_quad : (n, 4, 2) corner coordinates (counter-clockwise), m.
    points : (n, 2) one point per quad, m.

    Returns
    -------
    xi, eta : (n,) natural coordinates such that Σ N_a(ξ, η) x_a = point. Exact after one step
        for parallelograms; points outside a quad give |ξ| or |η| > 1.
    """
    quad = np.asarray(xyz_quad, dtype=float)
    pts = np.asarray(points, dtype=float)
    if quad.ndim != 3 or quad.shape[1:] != (4, 2) or pts.shape != (quad.shape[0], 2):
        raise ValueError(f"inverse_bilinear_map: got quads {quad.shape} and points {pts.shape}; "
                         "expected (n, 4, 2) and (n, 2)")
    xi = np.zeros(quad.shape[0])
    eta = np.zeros(quad.shape[0])
    for _ in range(max_iter):
        n_val = 0.25 * (1.0 + _XI_NODES * xi[:, None]) * (1.0 + _ETA_NODES * eta[:, None])
        d_xi = 0.25 * _XI_NODES * (1.0 + _ETA_NODES * eta[:, None])
        d_eta = 0.25 * _ETA_NODES * (1.0 + _XI_NODES * xi[:, None])
        residual = pts - np.einsum("na,nad->nd", n_val, quad)
        jac = np.stack([np.einsum("na,nad->nd", d_xi, quad),
                        np.einsum("na,nad->nd", d_eta, quad)], axis=2)  # (n, d, [ξ, η])
        step = np.linalg.solve(jac, residual[:, :, None])[:, :, 0]
        xi, eta = xi + step[:, 0], eta + step[:, 1]
        if np.max(np.abs(step)) < tol:
            break
    return xi, eta


def shell_local_frame(xyz):
    """Mean-plane local frame and in-plane corner coordinates.

    Parameters
    ----------
    xyz : (n, 4, 3) corner coordinates, counter-clockwise seen from the normal side, m.

    Returns
    -------
    R : (n, 3, 3) rows = local x, y, normal unit vectors in global components.
    xy : (n, 4, 2) corner coordinates in the local frame (origin at the corner centroid), m.
    """
    xyz = np.asarray(xyz, dtype=float)
    if xyz.ndim != 3 or xyz.shape[1:] != (4, 3):
        raise ValueError(f"shell corner coordinates have shape {xyz.shape}; expected (n, 4, 3)")
    normal, _ = unit_rows(np.cross(xyz[:, 2] - xyz[:, 0], xyz[:, 3] - xyz[:, 1]),
                          lambda e: f"shell element {e} has zero area (corners "
                          f"{xyz[e].tolist()}); expected four distinct corners")
    ex = 0.5 * (xyz[:, 1] + xyz[:, 2] - xyz[:, 0] - xyz[:, 3])
    ex = ex - np.sum(ex * normal, axis=1)[:, None] * normal
    ex = ex / np.linalg.norm(ex, axis=1)[:, None]
    ey = np.cross(normal, ex)
    R = np.stack([ex, ey, normal], axis=1)
    rel = xyz - xyz.mean(axis=1, keepdims=True)
    xy = np.einsum("nai,nji->naj", rel, R[:, :2])
    return R, xy


def _jacobian(xy, xi, eta):
    """Jacobian J[k, l] = ∂x_l/∂ξ_k at given points: (n, p, 2, 2)."""
    d_xi, d_eta = _shape_derivatives(xi, eta)
    dnat = np.stack([d_xi, d_eta], axis=1)  # (p, 2, 4)
    return np.einsum("pka,nal->npkl", dnat, xy), dnat


def _kinematics(xy):
    """Strain–displacement matrices at the 2×2 Gauss points, element-local DOFs.

    Parameters
    ----------
    xy : (n, 4, 2) local corner coordinates, m.

    Returns
    -------
    dict with ``N`` (4 gp, 4), ``detJ`` (n, 4), ``Bm`` (n, 4, 3, 24) membrane strains
    [εx, εy, γxy], ``Bd`` (n, 4, 24) drilling misfit θz − ω, ``Bb`` (n, 4, 3, 24) curvatures
    [κx, κy, κxy] and ``Bs`` (n, 4, 2, 24) MITC4 transverse shear strains [γxz, γyz].
    """
    n = xy.shape[0]
    gxi, geta = _GAUSS[:, 0], _GAUSS[:, 1]
    jac, dnat = _jacobian(xy, gxi, geta)
    det = jac[..., 0, 0] * jac[..., 1, 1] - jac[..., 0, 1] * jac[..., 1, 0]
    bad = np.flatnonzero(~np.all(det > 0.0, axis=1))
    if bad.size:
        raise ValueError(f"shell element {bad[0]} has a non-positive Jacobian (corners "
                         f"{xy[bad[0]].tolist()} in its plane); expected a convex quad with "
                         "counter-clockwise corners")
    inv = np.linalg.inv(jac)  # (n, p, 2, 2): ∂ξ_k/∂x_l stored as inv[l, k]
    dxy = np.einsum("nplk,pka->npla", inv, dnat)  # (n, p, 2 [x, y], 4)
    shape = bilinear_shape_functions(gxi, geta)  # (p, 4)
    dNx, dNy = dxy[:, :, 0], dxy[:, :, 1]

    Bm = np.zeros((n, 4, 3, 4, 6))
    Bm[:, :, 0, :, _U] = dNx
    Bm[:, :, 1, :, _V] = dNy
    Bm[:, :, 2, :, _U] = dNy
    Bm[:, :, 2, :, _V] = dNx

    Bd = np.zeros((n, 4, 4, 6))
    Bd[:, :, :, _U] = 0.5 * dNy
    Bd[:, :, :, _V] = -0.5 * dNx
    Bd[:, :, :, _RZ] = shape[None]

    # Mindlin rotations: βx = θy, βy = −θx (u = z·βx, v = z·βy)
    Bb = np.zeros((n, 4, 3, 4, 6))
    Bb[:, :, 0, :, _RY] = dNx
    Bb[:, :, 1, :, _RX] = -dNy
    Bb[:, :, 2, :, _RY] = dNy
    Bb[:, :, 2, :, _RX] = -dNx

    Bs = _mitc4_shear(xy, inv, gxi, geta)
    return {"N": shape, "detJ": det, "Bm": Bm.reshape(n, 4, 3, 24),
            "Bd": Bd.reshape(n, 4, 24), "Bb": Bb.reshape(n, 4, 3, 24),
            "Bs": Bs.reshape(n, 4, 2, 24)}


def _covariant_shear_rows(xy, xi, eta, direction: int):
    """Rows of the covariant shear strain e_{ξz} (direction 0) or e_{ηz} (1) at points.

    e_k = ∂w/∂ξ_k + βx ∂x/∂ξ_k + βy ∂y/∂ξ_k, with βx = θy, βy = −θx; returns (n, p, 4, 6).
    """
    jac, dnat = _jacobian(xy, xi, eta)
    shape = bilinear_shape_functions(xi, eta)  # (p, 4)
    rows = np.zeros(jac.shape[:2] + (4, 6))
    rows[..., _W] = dnat[None, :, direction]
    rows[..., _RY] = shape[None] * jac[:, :, direction, 0, None]
    rows[..., _RX] = -shape[None] * jac[:, :, direction, 1, None]
    return rows


def _mitc4_shear(xy, inv, gxi, geta):
    """MITC4 assumed transverse shear B at Gauss points (Dvorkin & Bathe 1984): (n, p, 2, 4, 6)."""
    e_xi = _covariant_shear_rows(xy, np.array([0.0, 0.0]), np.array([-1.0, 1.0]), 0)
    e_eta = _covariant_shear_rows(xy, np.array([-1.0, 1.0]), np.array([0.0, 0.0]), 1)
    w_lo_eta, w_hi_eta = 0.5 * (1.0 - geta), 0.5 * (1.0 + geta)
    w_lo_xi, w_hi_xi = 0.5 * (1.0 - gxi), 0.5 * (1.0 + gxi)
    cov = np.stack([
        w_lo_eta[None, :, None, None] * e_xi[:, 0:1] + w_hi_eta[None, :, None, None] * e_xi[:, 1:2],
        w_lo_xi[None, :, None, None] * e_eta[:, 0:1] + w_hi_xi[None, :, None, None] * e_eta[:, 1:2],
    ], axis=2)  # (n, p, 2 [ξ, η], 4, 6)
    # Cartesian γ = J⁻¹ e_cov; inv[l, k] = ∂ξ_k/∂x_l
    return np.einsum("nplk,npkaj->nplaj", inv, cov)


def _as_stack(value, n: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"shell property {name} has shape {arr.shape}; expected () or ({n},)")
    return arr


def _plane_stress(E, nu, factor):
    """Isotropic plane-stress matrices factor·E/(1−ν²)[[1,ν,0],[ν,1,0],[0,0,(1−ν)/2]]: (n,3,3)."""
    c = factor * E / (1.0 - nu**2)
    D = np.zeros((E.shape[0], 3, 3))
    D[:, 0, 0] = D[:, 1, 1] = c
    D[:, 0, 1] = D[:, 1, 0] = c * nu
    D[:, 2, 2] = c * 0.5 * (1.0 - nu)
    return D


def shell_matrices(xyz, thickness, E, nu, rho, added_mass_per_area=0.0):
    """Stiffness and consistent mass of flat four-node shells (MITC4 + Hughes–Brezzi drilling).

    Parameters
    ----------
    xyz : (n, 4, 3) corner coordinates, counter-clockwise, m.
    thickness : (n,) or scalar t, m.
    E : (n,) or scalar Young's modulus, Pa.
    nu : (n,) or scalar Poisson ratio, in [0, 0.5).
    rho : (n,) or scalar density, kg/m³.
    added_mass_per_area : (n,) or scalar non-structural mass, kg/m² (translational only).

    Returns
    -------
    K, M : (n, 24, 24) global stiffness and mass stacks; DOFs node by node, per node
        [ux, uy, uz, rx, ry, rz] in global components. See the module docstring for the
        formulation, the local frame and the drilling stiffness γ = G·t.
    """
    R, xy = shell_local_frame(xyz)
    n = R.shape[0]
    t, E, nu, rho, added = (_as_stack(v, n, name) for v, name in
                            ((thickness, "thickness"), (E, "E"), (nu, "nu"), (rho, "rho"),
                             (added_mass_per_area, "added_mass_per_area")))
    bad = np.flatnonzero(~((t > 0) & (E > 0) & (nu >= 0) & (nu < 0.5) & (rho >= 0)
                           & (added >= 0)))
    if bad.size:
        i = bad[0]
        raise ValueError(f"shell element {i}: thickness={t[i]}, E={E[i]}, nu={nu[i]}, "
                         f"rho={rho[i]}, added_mass_per_area={added[i]}; expected t > 0, E > 0, "
                         "0 <= nu < 0.5, rho >= 0, added mass >= 0")
    K = np.empty((n, 24, 24))
    M = np.empty((n, 24, 24))
    # chunks bound the (chunk, 4, 3, 24)-sized kinematic temporaries (about 25 kB per element)
    for lo in range(0, n, CHUNK):
        part = slice(lo, min(lo + CHUNK, n))
        K[part], M[part] = _shell_chunk(R[part], xy[part], t[part], E[part], nu[part],
                                        rho[part], added[part])
    return K, M


def _shell_chunk(R, xy, t, E, nu, rho, added):
    """Global (K, M) stacks (n, 24, 24) of one chunk of validated elements."""
    n = R.shape[0]
    kin = _kinematics(xy)
    dA = kin["detJ"]  # Gauss weights are 1 for the 2×2 rule
    G = E / (2.0 * (1.0 + nu))
    Dm = _plane_stress(E, nu, t)
    Db = _plane_stress(E, nu, t**3 / 12.0)
    ks = SHEAR_CORRECTION * G * t
    eye2 = np.broadcast_to(np.eye(2), (n, 2, 2)) * ks[:, None, None]
    k_local = (_btdb(kin["Bm"], Dm, dA) + _btdb(kin["Bb"], Db, dA) + _btdb(kin["Bs"], eye2, dA)
               + _btdb(kin["Bd"][:, :, None], (G * t)[:, None, None], dA))
    m_local = _local_mass(kin["N"], dA, rho * t + added, rho * t**3 / 12.0)
    return rotate_to_global(k_local, R), rotate_to_global(m_local, R)


def _btdb(B, D, dA):
    """Σ_p B_pᵀ D B_p dA_p for B (n, p, s, nd), D (n, s, s), dA (n, p): (n, nd, nd).

    Stacked matmuls over the element axis (BLAS) rather than a multi-operand einsum.
    """
    n, p, s, nd = B.shape
    DB = (D[:, None] @ B) * dA[:, :, None, None]
    return np.swapaxes(B.reshape(n, p * s, nd), 1, 2) @ DB.reshape(n, p * s, nd)


def _local_mass(shape, dA, m_area, i_area):
    """Consistent mass: ∫ Nᵀ N dA on each DOF, times m_area (translations) or i_area (rotations)."""
    nn = np.einsum("pa,pb,np->nab", shape, shape, dA)  # (n, 4, 4)
    per_dof = np.stack([m_area, m_area, m_area, i_area, i_area, i_area], axis=1)  # (n, 6)
    m = np.einsum("nab,nc,cd->nacbd", nn, per_dof, np.eye(6))
    return m.reshape(-1, 24, 24)


def shell_strains(xyz, u_elem):
    """Generalised strains at the 2×2 Gauss points, element-local axes.

    Parameters
    ----------
    xyz : (n, 4, 3) corner coordinates, m.
    u_elem : (n, 24) element DOF values in global components (ordering as shell_matrices).

    Returns
    -------
    membrane : (n, 4, 3) [εx, εy, γxy]; curvature : (n, 4, 3) [κx, κy, κxy] (1/m, κx = ∂βx/∂x
    with βx = θy, βy = −θx); shear : (n, 4, 2) MITC4 [γxz, γyz]. Gauss points ordered
    (−g,−g), (g,−g), (g,g), (−g,g), g = 1/√3.
    """
    R, xy = shell_local_frame(xyz)
    u_local = np.einsum("nij,nbj->nbi", R, np.asarray(u_elem, float).reshape(-1, 8, 3))
    u_local = u_local.reshape(-1, 24)
    kin = _kinematics(xy)
    return (np.einsum("npia,na->npi", kin["Bm"], u_local),
            np.einsum("npia,na->npi", kin["Bb"], u_local),
            np.einsum("npia,na->npi", kin["Bs"], u_local))
