"""Response statistics and dynamic amplification factor (DAF) studies with code values.

Layers: array functions (:mod:`.statistics`, :mod:`.static`, :mod:`.codes`); the road samples
of a study (:mod:`.roads`, common random numbers); one Monte Carlo cell (:mod:`.cells`, the FE
bridge's girders in :mod:`.fe_bridge`); the grid of cells as units of work (:mod:`.grid`); the
study types (:mod:`.studies`, input schema :mod:`.study_file`); the report and the command on
top (:mod:`fe_update.report.daf`, :mod:`fe_update.cli.daf`).
"""

from fe_update.daf.codes import (
                                 AASHTO_LRFD_IM,
                                 CodeValue,
                                 aashto_lrfd_daf,
                                 code_values,
                                 irc6_impact_factor,
                                 ohbdc_1983_dla,
)
from fe_update.daf.statistics import (
                                 DAFStatistics,
                                 EnsembleStatistics,
                                 daf_samples,
                                 daf_statistics,
                                 ensemble_statistics,
                                 peak_response,
)

__all__ = [
                                 "AASHTO_LRFD_IM",
                                 "CodeValue",
                                 "DAFStatistics",
                                 "EnsembleStatistics",
                                 "aashto_lrfd_daf",
                                 "code_values",
                                 "daf_samples",
                                 "daf_statistics",
                                 "ensemble_statistics",
                                 "irc6_impact_factor",
                                 "ohbdc_1983_dla",
                                 "peak_response",
]
