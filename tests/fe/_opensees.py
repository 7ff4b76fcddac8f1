"""OpenSeesPy helpers shared by the element verification tests (the peer solver)."""


def run_linear_static(ops) -> None:
    """One linear static step of the OpenSees model defined so far (loads in pattern 1): full
    general system, plain numbering and constraints, load control 1.0."""
    ops.system("FullGeneral")
    ops.numberer("Plain")
    ops.constraints("Plain")
    ops.integrator("LoadControl", 1.0)
    ops.algorithm("Linear")
    ops.analysis("Static")
    ops.analyze(1)
