"""Two-node 3-D Euler–Bernoulli frame element, batched over elements.

Formulation: J. S. Przemieniecki (1968), *Theory of Matrix Structural Analysis*, McGraw-Hill,
§5.6 (stiffness of a space frame element, shear deformation neglected) and §11.6 (consistent
mass: axial, both bending planes and torsion; the rotary inertia of the bending sections is
neglected, as for an Euler–Bernoulli member).

Local axes follow OpenSees ``geomTransf Linear $tag vecxz``:

* local x = (xj − xi) / L,
* local y = normalize(vecxz × x),
* local z = x × y (so local z lies in the plane of x and ``vecxz``).

Section properties follow OpenSees ``elasticBeamColumn A E G J Iy Iz``: ``Iz`` (m⁴) resists
bending in the local x–y plane (displacement along local y, rotation about local z) and ``Iy``
(m⁴) resists bending in the local x–z plane (displacement along local z, rotation about local y).
"""

from __future__ import annotations

import numpy as np

_PARALLEL_TOL = 1e-8


def _as_stack(value, n: int, name: str) -> np.ndarray:
    """Broadcast a scalar or (n,) section property to a float (n,) array."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"frame property {name} has shape {arr.shape}; expected () or ({n},)")
    return arr


def unit_rows(v: np.ndarray, zero_message) -> tuple[np.ndarray, np.ndarray]:
    """Rows of v (n, 3) scaled to unit length, and their lengths (n,); a row of zero (or
    non-finite) length raises ValueError(``zero_message(row index)``)."""
    size = np.linalg.norm(v, axis=1)
    bad = np.flatnonzero(~(size > 0.0))
    if bad.size:
        raise ValueError(zero_message(int(bad[0])))
    return v / size[:, None], size


def frame_local_axes(xi: np.ndarray, xj: np.ndarray, vref: np.ndarray):
    """Element lengths and direction cosines.

    Parameters
    ----------
    xi, xj : (n, 3) end-node coordinates, m.
    vref : (n, 3) or (3,) vector in the local x–z plane (OpenSees ``vecxz``), not parallel to
        the element axis.

    Returns
    -------
    length : (n,) element lengths, m.
    R : (n, 3, 3) rotation whose rows are the local x, y, z unit vectors in global components
        (so ``u_local = R @ u_global``).
    """
    xi = np.atleast_2d(np.asarray(xi, dtype=float))
    xj = np.atleast_2d(np.asarray(xj, dtype=float))
    vref = np.broadcast_to(np.asarray(vref, dtype=float), xi.shape)
    ex, length = unit_rows(xj - xi, lambda e: f"frame element {e} has zero length (xi = xj = "
                           f"{xi[e]}); expected distinct end nodes")
    y = np.cross(vref, ex)
    ny = np.linalg.norm(y, axis=1)
    scale = np.linalg.norm(vref, axis=1)
    bad = np.flatnonzero(~(ny > _PARALLEL_TOL * scale))
    if bad.size:
        raise ValueError(f"frame element {bad[0]}: vref {vref[bad[0]]} is parallel to the axis "
                         f"{ex[bad[0]]} (or zero); expected a vector in the local x-z plane")
    ey = y / ny[:, None]
    ez = np.cross(ex, ey)
    return length, np.stack([ex, ey, ez], axis=1)


def _local_stiffness(L, E, G, A, Iy, Iz, J) -> np.ndarray:
    """Local 12×12 stiffness stack (Przemieniecki 1968, eq. 5.116), shape (n, 12, 12)."""
    n = L.shape[0]
    k = np.zeros((n, 12, 12))
    ea, gj = E * A / L, G * J / L
    for a, b, val in ((0, 0, ea), (0, 6, -ea), (3, 3, gj), (3, 9, -gj)):
        k[:, a, b] = val
    # bending in x–y plane: (v, θz); θz = +dv/dx
    _fill_bending(k, (1, 5, 7, 11), E * Iz / L**3, L, sign=1.0)
    # bending in x–z plane: (w, θy); θy = −dw/dx flips the coupling terms
    _fill_bending(k, (2, 4, 8, 10), E * Iy / L**3, L, sign=-1.0)
    _symmetrise_axial_torsion(k)
    return k


def _fill_bending(k, idx, c, L, sign):
    """Add the Hermite bending block (c·[12, 6L, …]) for DOFs idx = (v1, θ1, v2, θ2)."""
    s = sign
    block = np.array([[12.0, 6.0 * s, -12.0, 6.0 * s],
                      [6.0 * s, 4.0, -6.0 * s, 2.0],
                      [-12.0, -6.0 * s, 12.0, -6.0 * s],
                      [6.0 * s, 2.0, -6.0 * s, 4.0]])
    power = np.array([[0, 1, 0, 1], [1, 2, 1, 2], [0, 1, 0, 1], [1, 2, 1, 2]])
    ix = np.ix_(range(k.shape[0]), idx, idx)
    k[ix] += c[:, None, None] * block[None] * L[:, None, None] ** power[None]


def _symmetrise_axial_torsion(k):
    """Copy the upper axial/torsion couplings to the lower triangle and the j–j diagonal."""
    for a in (0, 3):
        k[:, a + 6, a] = k[:, a, a + 6]
        k[:, a + 6, a + 6] = k[:, a, a]


def _local_mass(L, rho, A, Iy, Iz) -> np.ndarray:
    """Local consistent mass stack (Przemieniecki 1968, eq. 11.42 without rotary inertia)."""
    n = L.shape[0]
    m = np.zeros((n, 12, 12))
    mass = rho * A * L
    polar = rho * (Iy + Iz) * L
    for a, total in ((0, mass), (3, polar)):
        m[:, a, a] = m[:, a + 6, a + 6] = total / 3.0
        m[:, a, a + 6] = m[:, a + 6, a] = total / 6.0
    block = np.array([[156.0, 22.0, 54.0, -13.0],
                      [22.0, 4.0, 13.0, -3.0],
                      [54.0, 13.0, 156.0, -22.0],
                      [-13.0, -3.0, -22.0, 4.0]])
    power = np.array([[0, 1, 0, 1], [1, 2, 1, 2], [0, 1, 0, 1], [1, 2, 1, 2]])
    flip = np.array([[1.0, -1.0, 1.0, -1.0], [-1.0, 1.0, -1.0, 1.0],
                     [1.0, -1.0, 1.0, -1.0], [-1.0, 1.0, -1.0, 1.0]])
    scaled = (mass / 420.0)[:, None, None] * block[None] * L[:, None, None] ** power[None]
    rows = range(n)
    m[np.ix_(rows, (1, 5, 7, 11), (1, 5, 7, 11))] = scaled
    m[np.ix_(rows, (2, 4, 8, 10), (2, 4, 8, 10))] = scaled * flip[None]
    return m


def rotate_to_global(k_local: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Return Tᵀ k T for a stack, T = blockdiag(R, …, R).

    Parameters
    ----------
    k_local : (n, 3·b, 3·b) stack with b three-component blocks (translations and rotations).
    R : (n, 3, 3) rows = local unit vectors in global components.

    Returns
    -------
    (n, 3·b, 3·b) stack in global components.
    """
    n, nd, _ = k_local.shape
    b = nd // 3
    # T is block diagonal: apply Rᵀ to each 3-row block and R to each 3-column block with
    # stacked 3×3 matmuls instead of forming the dense (nd × nd) T
    left = np.swapaxes(R, 1, 2)[:, None] @ k_local.reshape(n, b, 3, nd)
    return (left.reshape(n, nd, b, 3) @ R[:, None]).reshape(n, nd, nd)


def frame_matrices(xi, xj, vref, E, G, A, Iy, Iz, J, rho):
    """Stiffness and consistent mass of 3-D Euler–Bernoulli frame elements, global axes.

    Przemieniecki (1968) two-node space frame, shear deformation neglected; consistent mass
    with axial, both bending planes and torsional (polar) inertia ρ·(Iy + Iz) per unit length;
    translational mass ρ·A per unit length.

    Parameters
    ----------
    xi, xj : (n, 3) end-node coordinates, m.
    vref : (n, 3) or (3,) OpenSees ``vecxz``: local z lies in the plane of the axis and vref;
        local y = normalize(vref × x), local z = x × y.
    E, G : (n,) or scalar Young's and shear moduli, Pa.
    A : (n,) or scalar area, m².
    Iy, Iz : (n,) or scalar second moments, m⁴. Iz resists bending in the local x–y plane,
        Iy in the local x–z plane (as OpenSees ``elasticBeamColumn``).
    J : (n,) or scalar St Venant torsion constant, m⁴.
    rho : (n,) or scalar density, kg/m³.

    Returns
    -------
    K, M : (n, 12, 12) global stiffness (N/m, N·m/rad …) and mass (kg, kg·m²) stacks. DOFs
        node by node, [ux, uy, uz, rx, ry, rz] per node, global components.
    """
    length, R = frame_local_axes(xi, xj, vref)
    n = length.shape[0]
    E, G, A, Iy, Iz, J, rho = (_as_stack(v, n, name) for v, name in
                               ((E, "E"), (G, "G"), (A, "A"), (Iy, "Iy"), (Iz, "Iz"),
                                (J, "J"), (rho, "rho")))
    k_local = _local_stiffness(length, E, G, A, Iy, Iz, J)
    m_local = _local_mass(length, rho, A, Iy, Iz)
    return rotate_to_global(k_local, R), rotate_to_global(m_local, R)
