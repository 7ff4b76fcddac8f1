"""The size of a bridge FE model and the memory of its modal analysis, known before meshing.

Counts follow the mesher (:mod:`fe_update.fe.mesh`): n_x = n_spans·elements_per_span + 1
deck x stations, n_y = 2·overhang divisions + (n_girders − 1)·elements_per_girder_bay + 1
y stations; after the rigid links are eliminated every deck node keeps 6 DOFs and every link
slave its released rotation about z.

Memory of :func:`fe_update.fe.modal.modal_analysis` (an upper bound):

* the SuperLU factor of K − σM, 30 bytes per non-zero of L + U (value, index and SuperLU's
  work arrays). With the minimum-degree ordering a structured n_x × n_y shell grid fills in
  like a band of width 6·min(n_x, n_y) (long decks) or like nested dissection,
  ≈ 36·(31/8)·N·log₂N for N nodes (George 1973; wide decks), whichever is smaller; both are
  scaled to bound the fill measured on 1 471 … 31 369-DOF meshes (1.3–2.1 × the measured
  factor);
* the element stacks and COO triplets of the assembly, 20 kB per shell;
* the Lanczos basis, 2·n_dof·(2·n_modes + 20) floats.

Measured peaks (rise of VmHWM) of eleven meshes from 11 to 209 MB: the estimate is 1.4–3.3
times each, never below (``tests/hostile/test_budget.py`` checks the bound).
"""

from __future__ import annotations

import math

from fe_update.budget import FLOAT, Estimate
from fe_update.fe.mesh import overhang_divisions
from fe_update.model import BridgeModel

#: bytes per non-zero of the LU factor
LU_BYTES_PER_NONZERO = 30
#: bytes per shell element during the assembly (24x24 K and M stacks and their triplets)
ASSEMBLY_BYTES_PER_SHELL = 20_000
#: band fill factor: nnz(L+U) <= BAND_FILL * n_dof * 6 * min(n_x, n_y)
BAND_FILL = 6.0
#: nested-dissection fill factor: nnz(L+U) <= ND_FILL * 36 * 31/8 * N * log2(N)
ND_FILL = 1.5


def grid_size(model: BridgeModel) -> tuple[int, int]:
    """(n_x, n_y): deck stations along and across the bridge."""
    g, mesh = model.geometry, model.mesh
    n_x = len(g.spans_m) * mesh.elements_per_span + 1
    n_y = 2 * overhang_divisions(model) + (g.girder_count - 1) * mesh.elements_per_girder_bay + 1
    return n_x, n_y


def reduced_dofs(model: BridgeModel) -> int:
    """DOFs after the rigid links are eliminated (6 per deck node + 1 per link slave)."""
    n_x, n_y = grid_size(model)
    slaves = model.geometry.girder_count * n_x
    if model.cross_girder is not None and model.geometry.girder_count > 1:
        lines = len(model.geometry.spans_m) * max(1, len(model.geometry.cross_girders_at))
        slaves += lines * n_y
    return 6 * n_x * n_y + slaves


def factor_nonzeros(model: BridgeModel) -> float:
    """Upper bound of nnz(L + U) of K − σM with the minimum-degree ordering."""
    n_x, n_y = grid_size(model)
    n_nodes = float(n_x) * n_y
    n_dof = reduced_dofs(model)
    band = BAND_FILL * n_dof * 6 * min(n_x, n_y)
    dissection = ND_FILL * 36 * 31 / 8 * n_nodes * math.log2(max(n_nodes, 2.0))
    return min(band, dissection)


def modal_estimate(model: BridgeModel, n_modes: int) -> Estimate:
    """Memory of the modal analysis of ``model`` with ``n_modes`` modes."""
    n_x, n_y = grid_size(model)
    n_dof = reduced_dofs(model)
    memory = (LU_BYTES_PER_NONZERO * factor_nonzeros(model)
              + ASSEMBLY_BYTES_PER_SHELL * float(n_x - 1) * (n_y - 1)
              + 2 * FLOAT * float(n_dof) * (2 * n_modes + 20))
    return Estimate(
        about="model",
        what=(f"FE modal analysis of model {model.name!r} ({n_x} x {n_y} deck stations, about "
              f"{n_dof:,} DOFs, {n_modes} modes)"),
        memory_bytes=memory,
        hint="use fewer mesh.elements_per_span, mesh.elements_per_girder_bay or modes")
