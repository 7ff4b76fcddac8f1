"""Options of one vehicle identification (every range declared once, here)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from fe_update.identify.measurement import MeasurementOptions
from fe_update.identify.priors import PriorSet

#: particles of each method when n_particles is not given
DEFAULT_PARTICLES = {"smc": 400, "bootstrap": 1000}


class IdentifyOptions(BaseModel):
    """Options of one identification (all ranges declared here).

    method : ``smc`` (default: tempered SMC over the whole record with the Student-t error
    model, :mod:`fe_update.identify.record_identification`) or ``bootstrap`` (the thesis's
    bootstrap particle filter with Liu-West moves, annealing and the least-squares refinement:
    the options from ``ess_threshold`` to ``refine_proposal_scale`` are its own).
    n_particles : default 400 (smc) or 1000 (bootstrap). measurement : the measurement chain
    (:class:`~fe_update.identify.measurement.MeasurementOptions`); weighing_error : relative
    std of the weighed axle loads (smc); tyre_factor : prior range factor of the tyre
    stiffnesses (smc); approach_m : run-up on the road before the entrance (smc; at least a
    few decay times of the truck's bounce, so that it arrives moving as the road made it
    move); mesh_refinement : the bridge's modes come from the model on a mesh this many times
    finer than its file's (smc; :func:`~fe_update.identify.forward.bridge_for_chain`: the
    mesh correction of a calibrated model); contact_length_m : the length of the tyre's
    raised-cosine patch over which the wheel sees the road (smc; default 0.25 m, a loaded
    truck tyre's contact length is 0.2-0.3 m: the wavelengths shorter than it do not reach
    the axle, while a survey every 0.1 m holds them); survey_filter : ``wiener`` (default:
    the road is the survey's Wiener estimate, which removes the survey error's attenuation
    bias) or ``none`` (smc; :mod:`fe_update.identify.survey`); survey_error : ``propagate``
    (default: the error the Wiener estimate leaves in the road is carried into the posterior,
    :mod:`fe_update.identify.road_uncertainty`) or ``ignore`` (the posterior is conditional on
    the road estimate; smc); prewarp :
    pre-warp the bridge modes for the Newmark step (smc; :func:`~fe_update.identify.forward.
    prewarped`); band_hz : width of the frequency bands with their own error covariance
    (smc);
    bridge_damping : ``measured`` (a Rayleigh law fitted to the measured modes' damping, sheet
    ``modes`` or the main job's OMA: :mod:`fe_update.identify.bridge_damping`; smc only) or
    ``model`` (every bridge mode at the model file's ratio); default None: ``measured`` with
    smc, ``model`` with bootstrap (see :attr:`uses_measured_damping`);
    fit_misfit / fail_misfit : misfit ratios above which the report says the model does not
    fit a sensor / the identification fails (smc); smc_ess : the tempering's ESS target.

    noise_ratio : measurement noise std as a fraction of each sensor's RMS over the filtered
    window (used unless noise_std_m_s2 is given); prior_width : see
    :func:`~fe_update.identify.vehicle_params.default_priors`; discount : Liu-West delta;
    free_vibration_s : also filter this long after the last axle leaves; substeps : Newmark
    steps per record sample (the coupled system is integrated at dt = 1 / (fs substeps) so
    that the bridge modes are resolved; the record is sampled every ``substeps`` levels);
    default :func:`auto_substeps`; move_when : Liu-West move at every step or only after resampling;
    outlier_sigma : gross-error guard of the likelihood (see ``VehicleParameterModel``);
    kernel_floor : floor of the Liu-West kernel std; anneal : noise-inflation factor of each
    pass over the record (default (10, 3, 1.5, 1): early passes with inflated noise find the
    region of the posterior without locking onto a wrong point, the final pass uses the noise
    and draws its initial particles from a Gaussian fitted to the previous pass, widened by
    ``proposal_inflation`` and importance-corrected to the prior, so it targets the posterior of
    the prior); the history is that of the final pass. refine : follow the filter by the
    whole-record least-squares refinement and importance-sampled posterior of
    :mod:`fe_update.identify.refine` (the reported mean, std and ci95 are then those of the
    refined posterior; the filter alone degenerates onto seed-dependent points, see there);
    refine_substeps : Newmark steps per sample of that stage (at least ``substeps``; finer
    steps remove the step-size part of the model error, which the filter's global search
    tolerates but the final fit would turn into bias); refine_proposal_scale : widening of
    the Laplace proposal of the final importance sampling; priors : the identified
    parameters and their priors (default :func:`~fe_update.identify.vehicle_params.
    default_priors` of ``prior_width`` around the nominal vehicle).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    vehicle_model: Literal[1, 2, 3] = 1
    method: Literal["smc", "bootstrap"] = "smc"
    n_particles: int | None = Field(default=None, ge=10, le=200_000)
    measurement: MeasurementOptions = MeasurementOptions()
    weighing_error: float = Field(default=0.01, gt=0.0, le=0.2)
    tyre_factor: float = Field(default=1.5, gt=1.0, le=4.0)
    approach_m: float = Field(default=30.0, ge=0.0, le=200.0)
    contact_length_m: float = Field(default=0.25, ge=0.0, le=1.0)
    survey_filter: Literal["wiener", "none"] = "wiener"
    survey_error: Literal["propagate", "ignore"] = "propagate"
    prewarp: bool = True
    mesh_refinement: float = Field(default=1.5, ge=1.0, le=4.0)
    bridge_damping: Literal["model", "measured"] | None = None
    band_hz: float = Field(default=2.5, gt=0.0, le=50.0)
    adjust: bool = True
    fit_misfit: float = Field(default=0.5, gt=0.0, le=1.0)
    fail_misfit: float = Field(default=0.9, gt=0.0, le=10.0)
    smc_ess: float = Field(default=0.3, gt=0.05, lt=1.0)
    ess_threshold: float = Field(default=0.5, gt=0.0, le=1.0)
    discount: float = Field(default=0.95, gt=1.0 / 3.0, le=1.0)
    noise_ratio: float = Field(default=0.05, gt=0.0, lt=1.0)
    noise_std_m_s2: float | None = Field(default=None, gt=0.0)
    prior_width: float = Field(default=0.5, gt=0.0, lt=1.9)
    free_vibration_s: float = Field(default=0.0, ge=0.0, le=30.0)
    substeps: int | None = Field(default=None, ge=1, le=50)
    move_when: Literal["always", "resampled"] = "resampled"
    outlier_sigma: float = Field(default=30.0, gt=3.0)
    kernel_floor: float = Field(default=0.003, ge=0.0, le=0.2)
    anneal: tuple[float, ...] = Field(default=(10.0, 3.0, 1.5, 1.0), min_length=1, max_length=6)
    proposal_inflation: float = Field(default=2.0, ge=1.0, le=10.0)
    refine: bool = True
    refine_substeps: int = Field(default=16, ge=1, le=50)
    refine_proposal_scale: float = Field(default=1.5, ge=1.0, le=5.0)
    priors: PriorSet | None = None

    @model_validator(mode="after")
    def _damping_needs_smc(self) -> IdentifyOptions:
        if self.bridge_damping == "measured" and self.method != "smc":
            raise ValueError(f"--bridge-damping measured is an option of --method smc, not of "
                             f"--method {self.method} (the bootstrap filter keeps the model "
                             f"file's ratio)")
        return self

    @field_validator("anneal")
    @classmethod
    def _anneal(cls, v):
        if any(not 1.0 <= f <= 100.0 for f in v) or v[-1] != 1.0:
            raise ValueError(f"anneal = {list(v)}: expected noise factors in [1, 100] ending "
                             f"with 1.0 (the last pass uses the stated noise)")
        return v

    @property
    def uses_measured_damping(self) -> bool:
        """Whether the bridge's modes take the measured modes' damping law: ``bridge_damping``
        as given, else the default method's choice (a deck's damping changes from mode to
        mode, and the ambient test measured it; the bootstrap filter keeps the model file's
        ratio, as the thesis did)."""
        if self.bridge_damping is not None:
            return self.bridge_damping == "measured"
        return self.method == "smc"

    @property
    def particles(self) -> int:
        """The number of particles: n_particles, or the method's default."""
        if self.n_particles is not None:
            return self.n_particles
        return DEFAULT_PARTICLES[self.method]

