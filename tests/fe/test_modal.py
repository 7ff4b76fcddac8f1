"""Assembled bridge and modal analysis: symmetry, rigid-body modes, total mass, mechanism,
shape interpolation, mode descriptions and MAC."""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from fe_update.errors import InputError, ModelError
from fe_update.fe import build_bridge, mac, mac_matrix, modal_analysis
from fe_update.fe.constraints import DOF_PER_NODE
from fe_update.fe.modal import describe_modes
from tests.fe._models import model_variant

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def small(example):
    """A coarse copy of the example (6 x 4 shells) for dense eigen solves."""
    return model_variant(example, mesh={"elements_per_span": 6, "elements_per_girder_bay": 1})


@pytest.fixture(scope="module")
def example_modes(example):
    return modal_analysis(example, n_modes=8)


def test_matrices_symmetric(example):
    """K and M are symmetric (energy forms) to round-off."""
    bridge = build_bridge(example)
    for A in (bridge.K, bridge.M):
        assert abs(A - A.T).max() <= 1e-12 * abs(A).max()


def test_free_bridge_has_six_rigid_body_modes(small):
    """With every bearing stiffness 0 the bridge floats: exactly 6 zero eigenvalues (dense
    scipy.linalg.eigh as the reference solver), the 7th clearly elastic."""
    free = model_variant(small, bearings={"vertical_N_m": 0.0, "longitudinal_N_m": 0.0,
                                     "transverse_N_m": 0.0})
    bridge = build_bridge(free)
    w2 = sla.eigh(bridge.K.toarray(), bridge.M.toarray(), eigvals_only=True,
                  subset_by_index=[0, 9])
    assert np.all(np.abs(w2[:6]) < 1e-6 * w2[6])
    assert np.sqrt(w2[6]) / (2 * np.pi) > 1.0


def test_total_mass_from_rigid_translation(example):
    """uᵀMu for a unit rigid translation equals the hand sum of the masses (kg):
    deck (ρt + added)·24·9, girders ρ·0.4·1.1·24·4, cross girders ρ·0.25·0.8·7.2·3."""
    bridge = build_bridge(example)
    hand = ((2450 * 0.2 + 120) * 24 * 9 + 2450 * 0.4 * 1.1 * 24 * 4
            + 2450 * 0.25 * 0.8 * 7.2 * 3)
    component = bridge.link.reduced_to_full % DOF_PER_NODE
    for comp in range(3):
        u = (component == comp).astype(float)
        assert u @ (bridge.M @ u) == pytest.approx(hand, rel=1e-12)


def test_modes_mass_normalised_sorted_and_signed(example_modes):
    """φᵀMφ = I and φᵀKφ = diag(ω²) (Rayleigh quotient identity); ascending; the largest
    vertical deck ordinate of each mode is positive."""
    m = example_modes
    phi = m.shapes.T
    np.testing.assert_allclose(phi.T @ (m.bridge.M @ phi), np.eye(m.n_modes), atol=1e-8)
    np.testing.assert_allclose(np.diag(phi.T @ (m.bridge.K @ phi)),
                               (2.0 * np.pi * m.frequencies_hz) ** 2, rtol=1e-8)
    assert np.all(np.diff(m.frequencies_hz) > 0)
    uz = m.shapes[:, m.bridge.deck_uz.ravel()]
    assert np.all(uz[np.arange(m.n_modes), np.argmax(np.abs(uz), axis=1)] > 0)


def test_sparse_shift_invert_matches_dense(small):
    """The eigsh shift-invert frequencies equal a dense scipy.linalg.eigh solve."""
    modes = modal_analysis(small, n_modes=6)
    bridge = modes.bridge
    w2 = sla.eigh(bridge.K.toarray(), bridge.M.toarray(), eigvals_only=True,
                  subset_by_index=[0, 5])
    np.testing.assert_allclose(modes.frequencies_hz, np.sqrt(w2) / (2 * np.pi), rtol=1e-8)


@pytest.mark.parametrize("bearings", [
    {"vertical_N_m": 0.0, "longitudinal_N_m": 0.0, "transverse_N_m": 0.0},
    {"longitudinal_N_m": 0.0},
])
def test_mechanism_is_a_model_error(small, bearings):
    """No stiffness against some rigid-body motion -> ModelError naming the bearings."""
    model = model_variant(small, bearings=bearings)
    with pytest.raises(ModelError, match=r"mechanism: \d+ near-zero-frequency mode.*bearings"):
        modal_analysis(model, n_modes=8)


def test_vertical_interpolation_nodal_and_bilinear(example):
    """N interpolates exactly at nodes and bilinearly inside a cell: a field
    uz = a + b·x + c·y + d·x·y is reproduced anywhere (bilinear is exact for it)."""
    bridge = build_bridge(example)
    mesh = bridge.mesh
    xyz = mesh.nodes[mesh.deck_grid]
    u = np.zeros(bridge.n_dof)

    def field(x, y):
        return 0.3 + 0.02 * x - 0.1 * y + 0.004 * x * y

    u[bridge.deck_uz] = field(xyz[..., 0], xyz[..., 1])
    nodes_xy = xyz[..., :2].reshape(-1, 2)
    np.testing.assert_allclose(bridge.vertical_interpolation(nodes_xy) @ u,
                               u[bridge.deck_uz.ravel()], rtol=1e-13)
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(0, 24, 50), rng.uniform(-4.5, 4.5, 50)])
    np.testing.assert_allclose(bridge.vertical_interpolation(pts) @ u,
                               field(pts[:, 0], pts[:, 1]), rtol=1e-12)
    # linear between two nodes along x: a quarter of the way
    a, b = bridge.deck_uz[3, 2], bridge.deck_uz[4, 2]
    v = np.zeros(bridge.n_dof)
    v[a], v[b] = 1.0, 5.0
    x = mesh.x_stations[3] + 0.25 * (mesh.x_stations[4] - mesh.x_stations[3])
    assert (bridge.vertical_interpolation([[x, mesh.y_stations[2]]]) @ v)[0] == \
        pytest.approx(2.0)


def test_off_deck_point_is_input_error(example):
    bridge = build_bridge(example)
    with pytest.raises(InputError, match=r"point 1 at \(x=25 m, y=0 m\) is off the deck"):
        bridge.vertical_interpolation([[1.0, 0.0], [25.0, 0.0]])


def test_descriptions_of_synthetic_shapes(example):
    """Classifier against shapes whose family is known by construction: uz = sin(πx/L)
    (bending), y·sin(πx/L) (torsion), uniform ux (longitudinal), uniform uy (lateral)."""
    bridge = build_bridge(example)
    xyz = bridge.mesh.nodes[bridge.mesh.deck_grid]
    s = np.sin(np.pi * xyz[..., 0] / 24.0)
    shapes = np.zeros((5, bridge.n_dof))
    shapes[0, bridge.deck_uz] = s
    shapes[1, bridge.deck_uz] = xyz[..., 1] * s
    shapes[2, bridge.deck_uz - 2] = 1.0
    shapes[3, bridge.deck_uz - 1] = 1.0
    shapes[4, bridge.deck_uz] = np.sin(2 * np.pi * xyz[..., 0] / 24.0)
    assert describe_modes(bridge, shapes) == ("vertical bending 1", "torsion 1",
                                              "longitudinal 1", "lateral 1",
                                              "vertical bending 2")


def test_example_first_modes(example_modes):
    """Example bridge: first vertical bending near the composite-beam estimate.

    Reference: π/(2L²)·sqrt(EI/m) per girder with the T of flange 2.25 x 0.2, web 0.4 x 1.1
    (I = 0.1399 m⁴, E ≈ 2.6-2.9e10 Pa) and m = total mass / (4·24 m) ≈ 3.3-3.5 Hz; the
    first longitudinal mode sqrt(8·2e7 / M_total)/2π = 4.05 Hz (rigid deck on the bearings).
    """
    m = example_modes
    assert m.descriptions[:3] == ("vertical bending 1", "longitudinal 1", "torsion 1")
    assert 3.2 < m.frequencies_hz[0] < 3.5
    total = ((2450 * 0.2 + 120) * 24 * 9 + 2450 * 0.44 * 24 * 4 + 2450 * 0.2 * 7.2 * 3)
    f_long = np.sqrt(8 * 2.0e7 / total) / (2 * np.pi)
    assert m.frequencies_hz[1] == pytest.approx(f_long, rel=0.01)


def test_vertical_at_matches_shapes_at_nodes(example_modes):
    m = example_modes
    grid = m.bridge.mesh.deck_grid
    pts = m.bridge.mesh.nodes[grid[[0, 6, 12, 18], 4], :2]
    np.testing.assert_allclose(m.vertical_at(pts),
                               m.shapes[:, m.bridge.deck_uz[[0, 6, 12, 18], 4]], rtol=1e-13)


def test_mac_hand_values():
    """MAC = |aᴴb|²/((aᴴa)(bᴴb)): a = [1,2,3], b = [1,0,1] -> 16/28; complex a = [1, i],
    b = [1, 1] -> |1 - i|²/(2·2) = 0.5; scale invariant; a mode with itself gives 1."""
    assert mac([1, 2, 3], [1, 0, 1]) == pytest.approx(16 / 28, rel=1e-14)
    assert mac([1, 1j], [1, 1]) == pytest.approx(0.5, rel=1e-14)
    assert mac([1, 2, 3], [-2, -4, -6]) == pytest.approx(1.0, rel=1e-14)
    A = np.array([[1, 2, 3], [1, 0, -1.0]])
    B = np.array([[1, 0, 1.0], [0, 1, 0], [3, 2, 1]])
    expected = np.array([[16 / 28, 4 / 14, 100 / 196], [0.0, 0.0, 4 / 28]])
    np.testing.assert_allclose(mac_matrix(A, B), expected, rtol=1e-14, atol=1e-16)
