"""Shell element patch tests (MacNeal & Harder 1985) and the bilinear map utilities."""

import numpy as np
import pytest

from fe_update.fe.elements import (
    bilinear_shape_functions,
    inverse_bilinear_map,
    shell_local_frame,
    shell_matrices,
    shell_strains,
)
from tests.fe._line_models import assemble_shells, element_dofs, grid_quads, node_dofs
from tests.fe._opensees import run_linear_static

# MacNeal & Harder (1985), "A proposed standard set of problems to test finite element
# accuracy", Finite Elements in Analysis and Design 1, 3–20, fig. 2: 0.24 × 0.12 patch.
PATCH_NODES = np.array([[0.0, 0.0], [0.24, 0.0], [0.24, 0.12], [0.0, 0.12],
                        [0.04, 0.02], [0.18, 0.03], [0.16, 0.08], [0.08, 0.08]])
PATCH_CONN = np.array([[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7], [4, 5, 6, 7]])
BOUNDARY, INTERIOR = np.arange(4), np.arange(4, 8)
PATCH_PROPS = {"thickness": 0.001, "E": 1.0e6, "nu": 0.25, "rho": 1.0}


def _rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _membrane_field(xy, spin):
    """MacNeal–Harder membrane state u = 1e-3(x + y/2), v = 1e-3(y + x/2) plus a rigid spin."""
    x, y = xy[:, 0], xy[:, 1]
    u = np.zeros((len(xy), 6))
    u[:, 0] = 1e-3 * (x + y / 2) - spin * y
    u[:, 1] = 1e-3 * (y + x / 2) + spin * x
    u[:, 5] = spin  # drilling rotation equals the continuum rotation ω
    return u


def _bending_field(xy):
    """MacNeal–Harder plate state w = 1e-3(x² + xy + y²)/2 with θx = ∂w/∂y, θy = −∂w/∂x."""
    x, y = xy[:, 0], xy[:, 1]
    u = np.zeros((len(xy), 6))
    u[:, 2] = 1e-3 * (x**2 + x * y + y**2) / 2
    u[:, 3] = 1e-3 * (y + x / 2)
    u[:, 4] = -1e-3 * (x + y / 2)
    return u


def _solve_patch(nodes3, field):
    """Prescribe ``field`` (N, 6) on the boundary nodes, solve for the interior ones."""
    K, _ = assemble_shells(nodes3, PATCH_CONN, **PATCH_PROPS)
    K = K.toarray()
    prescribed = node_dofs(BOUNDARY, range(6))
    free = node_dofs(INTERIOR, range(6))
    u = np.zeros(K.shape[0])
    u[prescribed] = field.ravel()[prescribed]
    u[free] = np.linalg.solve(K[np.ix_(free, free)], -K[np.ix_(free, prescribed)] @ u[prescribed])
    return u


def _local_components(nodes3, tensor):
    """[Txx, Tyy, 2·Txy] of a global 3×3 symmetric tensor in each patch element's local frame."""
    R, _ = shell_local_frame(nodes3[PATCH_CONN])
    local = np.einsum("nij,jk,nlk->nil", R, tensor, R)
    return np.stack([local[:, 0, 0], local[:, 1, 1], 2.0 * local[:, 0, 1]], axis=1)


def _in_space(field, Q):
    """Rotate the translation and rotation vectors of a (N, 6) field by Q."""
    return np.concatenate([field[:, :3] @ Q.T, field[:, 3:] @ Q.T], axis=1)


@pytest.mark.parametrize("Q", [np.eye(3), _rotation([1.0, -2.0, 0.5], 0.9)],
                         ids=["plane", "rotated"])
@pytest.mark.parametrize("spin", [0.0, 2e-3])
def test_membrane_patch(Q, spin):
    """MacNeal & Harder (1985) membrane patch: constant strain εx = εy = γxy = 1e-3 on distorted
    quads; interior nodes reproduced to 1e-8 and strains constant at every Gauss point. The
    added rigid spin with θz = ω checks that the Hughes–Brezzi drilling term is consistent."""
    nodes3 = np.column_stack([PATCH_NODES, np.zeros(8)]) @ Q.T
    exact = _in_space(_membrane_field(PATCH_NODES, spin), Q)
    u = _solve_patch(nodes3, exact)
    interior = u.reshape(8, 6)[INTERIOR]
    np.testing.assert_allclose(interior, exact[INTERIOR], rtol=0, atol=1e-8 * np.abs(exact).max())
    membrane, curvature, shear = shell_strains(nodes3[PATCH_CONN], u[element_dofs(PATCH_CONN)])
    expected = _local_components(nodes3, Q @ np.array([[1.0, 0.5, 0], [0.5, 1.0, 0], [0, 0, 0]])
                                 @ Q.T * 1e-3)
    np.testing.assert_allclose(membrane, np.broadcast_to(expected[:, None], membrane.shape),
                               rtol=0, atol=1e-8 * 1e-3)
    scale = 1e-3 / 0.12  # strain over patch size: the natural curvature scale
    np.testing.assert_allclose(curvature, 0.0, atol=1e-8 * scale)
    np.testing.assert_allclose(shear, 0.0, atol=1e-8 * 1e-3)


@pytest.mark.parametrize("Q", [np.eye(3), _rotation([0.3, 1.0, -0.7], 1.3)],
                         ids=["plane", "rotated"])
def test_bending_patch(Q):
    """MacNeal & Harder (1985) plate patch: w = 1e-3(x² + xy + y²)/2 gives constant curvatures
    κx = κy = κxy = −1e-3 (βx = θy, βy = −θx) and zero transverse shear, which MITC4 reproduces
    exactly on distorted quads: interior nodes to 1e-8, curvatures constant to 1e-8."""
    nodes3 = np.column_stack([PATCH_NODES, np.zeros(8)]) @ Q.T
    exact = _in_space(_bending_field(PATCH_NODES), Q)
    u = _solve_patch(nodes3, exact)
    interior = u.reshape(8, 6)[INTERIOR]
    np.testing.assert_allclose(interior, exact[INTERIOR], rtol=0, atol=1e-8 * np.abs(exact).max())
    membrane, curvature, shear = shell_strains(nodes3[PATCH_CONN], u[element_dofs(PATCH_CONN)])
    # κ = [∂βx/∂x, ∂βy/∂y, ∂βx/∂y + ∂βy/∂x] = −[w,xx, w,yy, 2w,xy]: tensor −1e-3·[[1, ½], [½, 1]]
    expected = _local_components(nodes3, Q @ np.array([[-1.0, -0.5, 0], [-0.5, -1.0, 0],
                                                       [0, 0, 0]]) @ Q.T * 1e-3)
    np.testing.assert_allclose(curvature, np.broadcast_to(expected[:, None], curvature.shape),
                               rtol=0, atol=1e-8 * 1e-3)
    np.testing.assert_allclose(membrane, 0.0, atol=1e-8 * 1e-3 * 0.12)
    np.testing.assert_allclose(shear, 0.0, atol=1e-8 * 1e-3 * 0.12)


def test_inverse_bilinear_map_recovers_natural_coordinates():
    """Inverse of the bilinear map x(ξ, η) = Σ N_a x_a on the distorted MacNeal–Harder quads:
    mapping known (ξ, η) forward and back recovers them to 1e-12 (reference: the forward map)."""
    rng = np.random.default_rng(7)
    quads = np.repeat(PATCH_NODES[PATCH_CONN], 20, axis=0)
    nat = rng.uniform(-1.0, 1.0, size=(len(quads), 2))
    shape = bilinear_shape_functions(nat[:, 0], nat[:, 1])
    np.testing.assert_allclose(shape.sum(axis=1), 1.0, rtol=1e-14)
    points = np.einsum("na,nad->nd", shape, quads)
    xi, eta = inverse_bilinear_map(quads, points)
    np.testing.assert_allclose(np.column_stack([xi, eta]), nat, atol=1e-12)


def test_shell_rejects_bow_tie_quad():
    """A self-intersecting (bow-tie) quad has a non-positive Jacobian at a Gauss point and is
    refused with a ValueError naming the element index."""
    xyz = np.column_stack([PATCH_NODES[[0, 5, 1, 4]], np.zeros(4)])[None]
    with pytest.raises(ValueError, match="shell element 0 has a non-positive Jacobian"):
        shell_matrices(xyz, **PATCH_PROPS)


def _cantilever_shell_vs_opensees(nodes, conn, loads, props, clamped):
    """Static cantilever (``clamped`` node indices fully fixed): displacements from
    shell_matrices and from OpenSeesPy ShellMITC4 with ElasticMembranePlateSection; returns
    both (N·6,) vectors."""
    import openseespy.opensees as ops
    K, _ = assemble_shells(nodes, conn, **props)
    K = K.toarray()
    free = np.setdiff1d(np.arange(K.shape[0]), node_dofs(clamped, range(6)))
    u = np.zeros(K.shape[0])
    u[free] = np.linalg.solve(K[np.ix_(free, free)], loads.ravel()[free])

    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    for i, p in enumerate(nodes):
        ops.node(i + 1, *map(float, p))
    for i in clamped:
        ops.fix(int(i + 1), 1, 1, 1, 1, 1, 1)
    ops.section("ElasticMembranePlateSection", 1, props["E"], props["nu"], props["thickness"],
                0.0)
    for e, c in enumerate(conn):
        ops.element("ShellMITC4", e + 1, *[int(k + 1) for k in c], 1)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    for i in np.flatnonzero(np.abs(loads).sum(axis=1) > 0):
        ops.load(int(i + 1), *map(float, loads[i]))
    run_linear_static(ops)
    reference = np.array([ops.nodeDisp(i + 1) for i in range(len(nodes))]).ravel()
    ops.wipe()
    return u, reference


SLAB = {"thickness": 0.05, "E": 3.0e10, "nu": 0.2, "rho": 2400.0}


def test_skewed_inclined_shell_matches_opensees():
    """Parallelogram 4×3 mesh (skew 0.3) in an inclined plane under general tip loads vs
    OpenSeesPy ShellMITC4: on affine quads OpenSees' MITC4 shear (Jacobian at the centre) equals
    Dvorkin–Bathe's, and its drilling term is the same Hughes–Brezzi γ = G·t, so all 6 DOFs
    agree to 1e-9 — this checks bending, shear, membrane, drilling and the local frame."""
    nodes, conn = grid_quads(4, 3, 2.0, 1.2)
    clamped = np.flatnonzero(np.isclose(nodes[:, 0], 0.0))
    loads = np.zeros((len(nodes), 6))
    loads[np.isclose(nodes[:, 0], 2.0)] = [2.0e4, -1.0e4, 3.0e3, 200.0, -300.0, 150.0]
    nodes[:, 0] += 0.3 * nodes[:, 1]
    nodes = nodes @ _rotation([0.2, 1.0, 0.4], 0.7).T
    u, reference = _cantilever_shell_vs_opensees(nodes, conn, loads, SLAB, clamped)
    np.testing.assert_allclose(u, reference, rtol=0, atol=1e-9 * np.abs(reference).max())


def test_distorted_membrane_with_drilling_matches_opensees():
    """Distorted flat 4×3 mesh under in-plane tip forces and drilling moments vs OpenSeesPy
    ShellMITC4 (membrane Q4 + Hughes–Brezzi drilling, γ = G·t, 2×2 Gauss): agree to 1e-9."""
    nodes, conn = grid_quads(4, 3, 2.0, 1.2)
    rng = np.random.default_rng(1)
    inner = (nodes[:, 0] > 0) & (nodes[:, 0] < 2.0) & (nodes[:, 1] > 0) & (nodes[:, 1] < 1.2)
    nodes[inner, :2] += rng.uniform(-0.08, 0.08, size=(inner.sum(), 2))
    loads = np.zeros((len(nodes), 6))
    loads[np.isclose(nodes[:, 0], 2.0)] = [1.0e4, 2.0e4, 0.0, 0.0, 0.0, 500.0]
    clamped = np.flatnonzero(np.isclose(nodes[:, 0], 0.0))
    u, reference = _cantilever_shell_vs_opensees(nodes, conn, loads, SLAB, clamped)
    np.testing.assert_allclose(u, reference, rtol=0, atol=1e-9 * np.abs(reference).max())
