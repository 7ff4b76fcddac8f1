"""Rigid links eliminated by a sparse transformation u = T·u_r (no penalty springs).

A slave node s tied rigidly to a master node m (offset r = x_s − x_m) moves with the master as
a rigid body (small rotations):

    u_s = u_m + θ_m × r,        θ_s = θ_m

(Cook, Malkus, Plesha & Witt, *Concepts and Applications of FEA*, 4th ed., §9.3, "rigid
elements"; the same kinematics as OpenSees ``rigidLink beam``). A slave DOF component listed in
``free_slave_dofs`` is not tied: it stays an independent DOF of the slave (the bridge frees the
rotation about z, see :mod:`fe_update.fe.bridge`). The reduced DOFs are every DOF that is not
tied, in full-DOF order (all six DOFs of each node that is not a slave, and the free components
of the slaves). K_r = Tᵀ K T and M_r = Tᵀ M T. DOF order per node: [ux, uy, uz, rx, ry, rz].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from fe_update.conventions import DOFS_PER_NODE as DOF_PER_NODE


@dataclass(frozen=True)
class LinkTransformation:
    """The rigid-link transformation.

    Attributes
    ----------
    T : (n_full_dof, n_reduced_dof) CSR, u_full = T @ u_reduced.
    reduced_to_full : (n_reduced_dof,) int, full DOF index of each reduced DOF.
    full_to_reduced : (n_full_dof,) int, reduced index of each full DOF, −1 for tied slave DOFs.
    """

    T: sp.csr_matrix
    reduced_to_full: np.ndarray
    full_to_reduced: np.ndarray

    def reduce(self, A: sp.spmatrix) -> sp.csr_matrix:
        """Tᵀ A T for a full (n_full_dof, n_full_dof) matrix."""
        return (self.T.T @ A @ self.T).tocsr()


def _cross_terms(r: np.ndarray) -> list[tuple[int, int, np.ndarray]]:
    """(translation component, rotation component, coefficient (n_link,)) of θ × r for the
    offsets r (n_link, 3) of the slaves from their masters."""
    ux, uy, uz, rx, ry, rz = range(6)
    return [(ux, ry, r[:, 2]), (ux, rz, -r[:, 1]),
            (uy, rz, r[:, 0]), (uy, rx, -r[:, 2]),
            (uz, rx, r[:, 1]), (uz, ry, -r[:, 0])]


def rigid_link_transformation(nodes: np.ndarray, links: np.ndarray,
                              free_slave_dofs: tuple[int, ...] = ()) -> LinkTransformation:
    """Build T for rigid links ``links`` ((n_link, 2) [slave, master]) among ``nodes`` (n, 3).

    ``free_slave_dofs`` lists DOF components (0…5 = ux…rz) of every slave left out of the tie
    (a translation may be freed only where its θ × r term vanishes). Each slave must appear
    once and no slave may be a master (one level of substitution); otherwise ValueError.
    """
    nodes = np.asarray(nodes, dtype=float)
    links = np.asarray(links, dtype=np.int64).reshape(-1, 2)
    n_nodes = nodes.shape[0]
    slaves, masters = links[:, 0], links[:, 1]
    if len(np.unique(slaves)) != len(slaves):
        raise ValueError("rigid links: a slave node is tied to more than one master")
    if np.isin(masters, slaves).any():
        raise ValueError("rigid links: a master node is itself a slave (chained links)")
    free = np.zeros(DOF_PER_NODE, dtype=bool)
    free[list(free_slave_dofs)] = True

    cross_terms = _cross_terms(nodes[slaves] - nodes[masters])
    for t_comp, r_comp, coef in cross_terms:
        if free[t_comp] and np.any(coef != 0.0):
            raise ValueError(f"rigid links: free slave DOF {t_comp} has an offset term; "
                             "expected only components without a rigid-body coupling")

    n_full = DOF_PER_NODE * n_nodes
    tied = np.zeros((n_nodes, DOF_PER_NODE), dtype=bool)
    tied[slaves] = ~free
    reduced_to_full = np.flatnonzero(~tied.ravel())
    full_to_reduced = np.full(n_full, -1, dtype=np.int64)
    full_to_reduced[reduced_to_full] = np.arange(len(reduced_to_full))

    # untied DOFs (masters, free nodes, free slave components): identity
    rows = [reduced_to_full]
    cols = [np.arange(len(reduced_to_full))]
    vals = [np.ones(len(reduced_to_full))]

    # tied slave DOFs: u_s = u_m + θ_m × r, θ_s = θ_m
    comp = np.flatnonzero(~free)
    m_full = DOF_PER_NODE * masters
    s_full = DOF_PER_NODE * slaves
    rows.append((s_full[:, None] + comp).ravel())
    cols.append(full_to_reduced[(m_full[:, None] + comp).ravel()])
    vals.append(np.ones(len(slaves) * len(comp)))
    for t_comp, r_comp, coef in cross_terms:
        if free[t_comp]:
            continue
        rows.append(s_full + t_comp)
        cols.append(full_to_reduced[m_full + r_comp])
        vals.append(coef)

    T = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n_full, len(reduced_to_full))).tocsr()
    T.eliminate_zeros()
    return LinkTransformation(T=T, reduced_to_full=reduced_to_full,
                              full_to_reduced=full_to_reduced)
