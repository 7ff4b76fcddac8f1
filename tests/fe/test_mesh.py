"""Mesher against the formulas of shared/spec/bridge-model.md (counts and coordinates by hand)."""

from pathlib import Path

import numpy as np
import pytest

from fe_update.fe.mesh import build_mesh, overhang_divisions
from tests.fe._models import model_variant

ROOT = Path(__file__).resolve().parents[2]


def test_example_counts(example):
    """Spec example by hand: 24 x 1 span -> 25 x stations; y: 1 + 3*2 + 1 = 8 divisions -> 9.

    overhang = 4.5 - 3.6 = 0.9 m, round(0.9/2.4*2) = round(0.75) = 1. Deck 25*9 = 225 nodes,
    girders 4*25 = 100, cross girders at x = 0, 12, 24 under y stations 1..7: 3*7 = 21 nodes.
    """
    mesh = build_mesh(example)
    assert mesh.x_stations.shape == (25,)
    np.testing.assert_allclose(mesh.y_stations,
                               [-4.5, -3.6, -2.4, -1.2, 0.0, 1.2, 2.4, 3.6, 4.5], atol=1e-12)
    assert mesh.n_nodes == 225 + 100 + 21
    assert mesh.shells.shape == (24 * 8, 4)
    assert mesh.girders.shape == (4 * 24, 2)
    assert mesh.cross_girders.shape == (3 * 6, 2)
    assert mesh.links.shape == (100 + 21, 2)
    assert mesh.bearing_nodes.shape == (8,)
    np.testing.assert_allclose(mesh.x_stations[mesh.cross_girder_ix], [0.0, 12.0, 24.0])


def test_example_coordinates(example):
    """Girder axis z = -(t/2 + d/2) = -0.65 m, cross girder -(0.1 + 0.4) = -0.5 m, deck z = 0;
    girders at y = (i - 1.5)*2.4; every link joins a node to the deck node straight above."""
    mesh = build_mesh(example)
    deck = mesh.nodes[mesh.deck_grid.ravel()]
    assert np.all(deck[:, 2] == 0.0)
    g_nodes = np.unique(mesh.girders)
    np.testing.assert_allclose(mesh.nodes[g_nodes, 2], -0.65)
    np.testing.assert_allclose(np.unique(mesh.nodes[g_nodes, 1]), [-3.6, -1.2, 1.2, 3.6])
    c_nodes = np.unique(mesh.cross_girders)
    np.testing.assert_allclose(mesh.nodes[c_nodes, 2], -0.5)
    np.testing.assert_allclose(np.unique(mesh.nodes[c_nodes, 1]),
                               [-3.6, -2.4, -1.2, 0.0, 1.2, 2.4, 3.6], atol=1e-12)
    slave, master = mesh.links.T
    np.testing.assert_allclose(mesh.nodes[slave, :2], mesh.nodes[master, :2])
    assert np.all(mesh.nodes[master, 2] == 0.0)
    assert not np.isin(master, slave).any()
    # a cross-girder node on a girder line is its own node (different z), linked to the deck
    on_line = c_nodes[np.isclose(np.abs(mesh.nodes[c_nodes, 1]), 3.6)]
    assert not np.isin(on_line, g_nodes).any()
    assert np.isin(on_line, slave).all()
    # bearings: girder nodes at x = 0 and x = 24
    b = mesh.nodes[mesh.bearing_nodes]
    np.testing.assert_allclose(np.unique(b[:, 0]), [0.0, 24.0])
    np.testing.assert_allclose(b[:, 2], -0.65)


def test_shells_counter_clockwise_and_cover_deck(example):
    """Quads are counter-clockwise seen from +z and their areas sum to 24 m x 9 m."""
    mesh = build_mesh(example)
    q = mesh.nodes[mesh.shells]
    area = 0.5 * np.cross(q[:, 2] - q[:, 0], q[:, 3] - q[:, 1])[:, 2]
    assert np.all(area > 0)
    assert area.sum() == pytest.approx(24.0 * 9.0, rel=1e-12)


@pytest.mark.parametrize("width, spacing, bay, expected", [
    (9.0, 2.4, 2, 1),     # overhang 0.9: round(0.75) = 1
    (12.0, 2.4, 3, 3),    # overhang 2.4: round(3.0) = 3
    (11.0, 2.4, 4, 3),    # overhang 1.9: round(3.1667) = 3
    (7.3, 2.4, 2, 1),     # overhang 0.05: round(0.04) = 0 -> max(1, 0) = 1
])
def test_overhang_divisions(example, width, spacing, bay, expected):
    """Spec: each overhang gets max(1, round(overhang / spacing * elements_per_girder_bay))."""
    model = model_variant(example, geometry={"deck_width_m": width, "girder_spacing_m": spacing},
                  mesh={"elements_per_girder_bay": bay})
    assert overhang_divisions(model) == expected
    mesh = build_mesh(model)
    assert len(mesh.y_stations) == 2 * expected + 3 * bay + 1
    assert mesh.y_stations[0] == pytest.approx(-width / 2)


def test_continuous_spans_and_snapping(example):
    """Spans [20, 30] with 10 divisions each: stations every 2 m, then every 3 m from x = 20.

    Fraction 0.37: span 1 target 7.4 -> nearest station 8.0; span 2 target 20 + 11.1 = 31.1
    -> nearest 32.0 (29.0 is 2.1 away). Fractions 1 of span 1 and 0 of span 2 share x = 20.
    """
    model = model_variant(example, geometry={"spans_m": [20.0, 30.0],
                                     "cross_girders_at": [0.0, 0.37, 1.0]},
                  mesh={"elements_per_span": 10})
    mesh = build_mesh(model)
    assert mesh.x_stations.shape == (21,)
    np.testing.assert_allclose(mesh.x_stations[:11], np.arange(0, 21, 2.0))
    np.testing.assert_allclose(mesh.x_stations[10:], np.arange(20, 51, 3.0))
    np.testing.assert_allclose(mesh.x_stations[mesh.support_ix], [0.0, 20.0, 50.0])
    np.testing.assert_allclose(mesh.x_stations[mesh.cross_girder_ix],
                               [0.0, 8.0, 20.0, 32.0, 50.0])
    assert mesh.bearing_nodes.shape == (4 * 3,)
    np.testing.assert_allclose(np.unique(mesh.nodes[mesh.bearing_nodes, 0]), [0.0, 20.0, 50.0])


def test_single_girder(example):
    """One girder (documented choice): each half of the deck gets elements_per_girder_bay
    divisions; no cross girders; the girder is on the centreline."""
    model = model_variant(example, geometry={"girder_count": 1, "girder_spacing_m": 0.0,
                                     "deck_width_m": 2.0}, mesh={"elements_per_girder_bay": 3})
    mesh = build_mesh(model)
    np.testing.assert_allclose(mesh.y_stations, np.linspace(-1, 1, 7), atol=1e-12)
    assert mesh.cross_girders.shape == (0, 2)
    np.testing.assert_allclose(mesh.nodes[np.unique(mesh.girders), 1], 0.0)


def test_no_cross_girder_table(example):
    """Without [cross_girder] there are no cross-girder nodes even with fractions listed."""
    data = example.model_dump()
    data["cross_girder"] = None
    model = type(example).model_validate(data)
    mesh = build_mesh(model)
    assert mesh.n_nodes == 225 + 100
