"""Finite-element kernels on stacks of elements (batch axis first, no per-element loop).

DOFs per node are ``DOF_NAMES`` in global components; element DOFs are ordered node by node.
"""

from fe_update.conventions import DOF_NAMES, DOFS_PER_NODE
from fe_update.fe.elements.frame import frame_local_axes, frame_matrices, rotate_to_global
from fe_update.fe.elements.shell import (
    bilinear_shape_functions,
    inverse_bilinear_map,
    shell_local_frame,
    shell_matrices,
    shell_strains,
)

__all__ = [
    "DOFS_PER_NODE",
    "DOF_NAMES",
    "bilinear_shape_functions",
    "frame_local_axes",
    "frame_matrices",
    "inverse_bilinear_map",
    "rotate_to_global",
    "shell_local_frame",
    "shell_matrices",
    "shell_strains",
]
