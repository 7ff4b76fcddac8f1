"""Verification of the Euler–Bernoulli frame element against closed-form beam dynamics."""

import numpy as np
import pytest

from tests.fe._line_models import free_frequencies, line_of_frames, node_dofs
from tests.fe._opensees import run_linear_static

L = 10.0
SECTION = {"E": 2.1e11, "G": 8.1e10, "A": 0.02, "Iy": 4.0e-4, "Iz": 1.5e-4, "J": 2.0e-4,
           "rho": 7850.0}
MASS_PER_LENGTH = SECTION["rho"] * SECTION["A"]
# roots of cos(βL)·cosh(βL) = −1 to 10 digits (the 6-digit values limit the h⁴ check)
CANTILEVER_BETA_L = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])
ALONG_X_VREF = (0.0, 0.0, 1.0)  # local y = global y, local z = global z


def _keep_only(n_nodes, components):
    """DOFs to delete so that only ``components`` remain at every node."""
    others = [c for c in range(6) if c not in components]
    return node_dofs(np.arange(n_nodes), others)


def _ss_bending(n_elem, plane):
    """SS beam along x restricted to one bending plane: (uz, ry) uses Iy, (uy, rz) uses Iz."""
    comps = (2, 4) if plane == "xz" else (1, 5)
    K, M, nodes = line_of_frames(n_elem, (0, 0, 0), (L, 0, 0), ALONG_X_VREF, SECTION)
    fixed = np.concatenate([_keep_only(len(nodes), comps), node_dofs([0, n_elem], [comps[0]])])
    return free_frequencies(K, M, fixed)[0]


def _cantilever_bending(n_elem):
    K, M, nodes = line_of_frames(n_elem, (0, 0, 0), (L, 0, 0), ALONG_X_VREF, SECTION)
    fixed = np.concatenate([_keep_only(len(nodes), (2, 4)), node_dofs([0], [2, 4])])
    return free_frequencies(K, M, fixed)[0]


def _ss_exact(inertia):
    n = np.arange(1, 5)
    return (n * np.pi / L) ** 2 * np.sqrt(SECTION["E"] * inertia / MASS_PER_LENGTH)


@pytest.mark.parametrize("plane, inertia", [("xz", "Iy"), ("xy", "Iz")])
def test_simply_supported_bending_modes(plane, inertia):
    """SS Euler–Bernoulli beam, ω_n = (nπ/L)²·sqrt(EI/m) (e.g. Clough & Penzien, Dynamics of
    Structures, §18-3). Iy governs bending in local x–z, Iz in local x–y (OpenSees convention).
    20 elements: first four modes within 0.5 %."""
    omega = _ss_bending(20, plane)[:4]
    exact = _ss_exact(SECTION[inertia])
    np.testing.assert_allclose(omega, exact, rtol=5e-3)


def test_cantilever_bending_modes():
    """Cantilever Euler–Bernoulli beam, ω_n = (β_n L)²/L²·sqrt(EI/m) with β_n L = 1.875104,
    4.694091, 7.854757, 10.995541 (Blevins, Formulas for Natural Frequency and Mode Shape,
    table 8-1). 20 elements: within 0.5 %."""
    omega = _cantilever_bending(20)[:4]
    exact = CANTILEVER_BETA_L**2 / L**2 * np.sqrt(SECTION["E"] * SECTION["Iy"] / MASS_PER_LENGTH)
    np.testing.assert_allclose(omega, exact, rtol=5e-3)


def test_bending_convergence_rate_is_fourth_order():
    """Hermite-cubic frame with consistent mass: frequency error O(h⁴) (Strang & Fix, An
    Analysis of the Finite Element Method, §6.3). Errors vs the SS and cantilever closed forms
    fall monotonically for 5, 10, 20, 40 elements with observed rate > 3."""
    meshes = [5, 10, 20, 40]
    exact_ss = _ss_exact(SECTION["Iy"])[[0, 3]]
    exact_cant = (CANTILEVER_BETA_L[[0, 3]] ** 2 / L**2
                  * np.sqrt(SECTION["E"] * SECTION["Iy"] / MASS_PER_LENGTH))
    err_ss = np.array([np.abs(_ss_bending(n, "xz")[[0, 3]] / exact_ss - 1.0) for n in meshes])
    err_c = np.array([np.abs(_cantilever_bending(n)[[0, 3]] / exact_cant - 1.0) for n in meshes])
    for err in (err_ss, err_c):
        assert np.all(np.diff(err, axis=0) < 0.0)
        rates = np.log2(err[:-1] / err[1:])
        assert np.all(rates > 3.0), rates


def test_torsion_and_axial_modes():
    """SS torsion: ω_n = (nπ/L)·sqrt(GJ/(ρ·Ip)), Ip = Iy + Iz; fixed–fixed axial:
    ω_n = (nπ/L)·sqrt(E/ρ) (Meirovitch, Fundamentals of Vibrations, §8.5). Linear interpolation
    with consistent mass: 40 elements within 0.5 % for n = 1..4, error rate ≈ h²."""
    n = np.arange(1, 5)
    exact = {3: n * np.pi / L * np.sqrt(SECTION["G"] * SECTION["J"]
                                        / (SECTION["rho"] * (SECTION["Iy"] + SECTION["Iz"]))),
             0: n * np.pi / L * np.sqrt(SECTION["E"] / SECTION["rho"])}
    for comp, ref in exact.items():
        errors = []
        for n_elem in (20, 40):
            K, M, nodes = line_of_frames(n_elem, (0, 0, 0), (L, 0, 0), ALONG_X_VREF, SECTION)
            fixed = np.concatenate([_keep_only(len(nodes), (comp,)),
                                    node_dofs([0, n_elem], [comp])])
            omega = free_frequencies(K, M, fixed)[0][:4]
            errors.append(np.abs(omega / ref - 1.0))
        assert np.all(errors[1] < 5e-3), errors[1]
        rates = np.log2(errors[0] / errors[1])
        np.testing.assert_allclose(rates, 2.0, atol=0.1)


def test_rotated_member_same_frequencies_and_local_axes():
    """Rotation invariance: a pinned–pinned member along an arbitrary direction has the same
    spectrum as along x, and its lowest bending mode (Iz < Iy) moves along the OpenSees local
    y = normalize(vecxz × x). Reference: the along-x model and the SS closed form."""
    direction = np.array([3.0, -2.0, 6.0]) / 7.0
    vref = np.array([1.0, 1.0, 0.0])
    K0, M0, _ = line_of_frames(20, (0, 0, 0), (L, 0, 0), ALONG_X_VREF, SECTION)
    origin = np.array([1.0, 2.0, -3.0])
    K1, M1, _ = line_of_frames(20, origin, origin + L * direction, vref, SECTION)
    pins = node_dofs([0, 20], [0, 1, 2])
    w0, _ = free_frequencies(K0, M0, pins)
    w1, shapes = free_frequencies(K1, M1, pins)
    # index 0 is the free rigid twist about the axis in both models
    np.testing.assert_allclose(w1[1:16], w0[1:16], rtol=1e-9)
    np.testing.assert_allclose(w1[1], _ss_exact(SECTION["Iz"])[0], rtol=1e-4)
    local_y = np.cross(vref, direction)
    local_y /= np.linalg.norm(local_y)
    mid = shapes[1, node_dofs([10], [0, 1, 2])]
    np.testing.assert_allclose(np.abs(mid @ local_y) / np.linalg.norm(mid), 1.0, atol=1e-9)


def test_static_tip_displacement_matches_opensees():
    """Inclined cantilever under a general tip load vs OpenSeesPy elasticBeamColumn with
    geomTransf Linear vecxz (the convention this element documents): same 6 tip DOFs to 1e-9."""
    import openseespy.opensees as ops
    xi, xj, vref = np.array([0.5, -1.0, 2.0]), np.array([4.0, 3.0, -1.0]), np.array([0.3, 1.0, 0.8])
    load = np.array([1.0e4, -2.0e4, 3.0e4, 5.0e3, -4.0e3, 7.0e3])
    n_elem = 4
    K, _, nodes = line_of_frames(n_elem, xi, xj, vref, SECTION)
    free = np.arange(6, K.shape[0])
    f = np.zeros(K.shape[0])
    f[-6:] = load
    tip = np.linalg.solve(K[np.ix_(free, free)], f[free])[-6:]

    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    for i, p in enumerate(nodes):
        ops.node(i + 1, *p)
    ops.fix(1, 1, 1, 1, 1, 1, 1)
    ops.geomTransf("Linear", 1, *vref)
    s = SECTION
    for e in range(n_elem):
        ops.element("elasticBeamColumn", e + 1, e + 1, e + 2, s["A"], s["E"], s["G"], s["J"],
                    s["Iy"], s["Iz"], 1)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(n_elem + 1, *load)
    run_linear_static(ops)
    reference = np.array(ops.nodeDisp(n_elem + 1))
    ops.wipe()
    np.testing.assert_allclose(tip, reference, rtol=1e-9, atol=1e-12 * np.abs(reference).max())
