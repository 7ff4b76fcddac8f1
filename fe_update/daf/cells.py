"""One Monte Carlo cell of a DAF study: its bridge and DAF channels, the static crawl, and the
roughness samples streamed through the VBI solver in chunks.

A cell is one bridge + vehicle + road setting. Its samples come from the study's road bank
(:mod:`fe_update.daf.roads`: the same realisations in every cell unless the study asks for
independent ones) and run as batched VBI passages of at most :data:`MEMORY_BUDGET_BYTES` of
response history each (batch axis = samples); of every sample only the peak response per DAF
channel is kept (and, for the figures, running sums of the ensemble statistics), so a cell of
10^5 samples needs no more memory than one chunk.

DAF channels: on an analytical beam, the station(s) of the study (deflection, or the beam's
sagging moment); on an FE bridge, the girders at the station: the deck deflection above each
girder line, or each girder's composite sagging moment from the FE modes
(:func:`fe_update.fe.section_forces.modal_girder_moments`). Each channel's static response is
the same vehicle's static wheel loads crawling over the bridge, by the same truncated modes
(or the closed form on a beam with ``static = "closed_form"``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from fe_update.conventions import kmh_to_m_s
from fe_update.daf.roads import RoadBank, cell_road, road_bank
from fe_update.daf.static import modal_influence, ss_point_influence, wheel_static_crawl
from fe_update.daf.statistics import (
    DAFStatistics,
    EnsembleStatistics,
    StreamingEnsemble,
    daf_statistics,
)
from fe_update.daf.study_file import DEFAULT_SPEED_KMH, StudyFile
from fe_update.scenario import build_bridge, build_vehicle, time_step
from fe_update.scenario.specs import BridgeSpec, mass_keys
from fe_update.vbi import ModalBridge, VBIStepper

#: response history kept per chunk of samples (bytes); bounds a cell's memory
MEMORY_BUDGET_BYTES = 256e6


@dataclass(frozen=True)
class CellBridge:
    """A cell's bridge and DAF channels.

    bridge : ModalBridge; length_m, spans_m; f1_hz the first flexural frequency (OHBDC);
    stations_xy (n_ch, 2) the channels' deck points (deflection there; on a beam also the x
    of its moment); labels (n_ch,); moment_modes (n_ch, n_modes) sagging moment per unit
    modal coordinate of FE girders, or None; influence ``(x (n,), y) -> (n, n_ch)`` static
    response per unit downward load; per_channel: a DAF per channel (FE girders) rather than
    one over all channels (beam stations).
    """

    bridge: ModalBridge
    length_m: float
    spans_m: list
    f1_hz: float
    stations_xy: np.ndarray
    labels: tuple[str, ...]
    moment_modes: np.ndarray | None
    influence: Callable
    per_channel: bool


@dataclass(frozen=True)
class CellResult:
    """One grid cell: DAF distribution and the data behind it.

    ``daf`` over samples (on an FE bridge: of the governing girder, the one with the largest
    static response); ``channel_daf`` label -> DAFStatistics per girder (FE) or empty;
    ``static_peak`` (m or N m); ``dynamic_peak_mean`` mean over samples of the peak dynamic
    response; ``f1_hz`` first flexural frequency; ``span_m``; ``loss_of_contact`` fraction of
    samples where some wheel lost contact; ``histories`` name -> EnsembleStatistics of the
    response histories (kept only where a study plots them, else empty); ``midspan_peaks``
    (n_samples,) peak midspan deflection per sample (with the histories).
    """

    params: dict
    span_m: float
    f1_hz: float
    static_peak: float
    dynamic_peak_mean: float
    daf: DAFStatistics
    loss_of_contact: float
    channel_daf: dict = field(default_factory=dict)
    histories: dict = field(default_factory=dict)
    midspan_peaks: np.ndarray | None = None
    n_steps: int = 0
    dt_s: float = 0.0


# ------------------------------------------------------------------------------ bridges
def bridge_properties(spec: BridgeSpec, span_m: float | None = None) -> tuple[float, float]:
    """(EI N m^2, mass kg/m) of the beam at ``span_m`` under ``spec.span_scaling``.

    ``fixed_section``: EI and mass as given. ``frequency_relation``: mass per length as given
    and EI chosen so that the first frequency follows ``f1 = coefficient_hz * L^-exponent``:
    ``EI = m (2 L^2 f1 / pi)^2`` (from ``f1 = (pi / (2 L^2)) sqrt(EI/m)``).
    """
    L = spec.span_m if span_m is None else float(span_m)
    sc = spec.span_scaling
    if span_m is None or sc.mode == "fixed_section":
        return spec.EI_Nm2, spec.mass_kg_m
    f1 = sc.coefficient_hz * L ** (-sc.exponent)
    return spec.mass_kg_m * (2.0 * L**2 * f1 / np.pi) ** 2, spec.mass_kg_m


def make_bridge(spec: BridgeSpec, span_m: float | None = None, n_modes: int | None = None):
    """Analytical simply supported beam of a cell (:func:`fe_update.scenario.build_bridge`)."""
    L = spec.span_m if span_m is None else float(span_m)
    EI, _ = bridge_properties(spec, span_m)
    return build_bridge(spec.model_copy(update={
        "span_m": L, "EI_Nm2": EI, "modes": spec.modes if n_modes is None else int(n_modes)}))


def daf_stations(study: StudyFile, span_m: float) -> np.ndarray:
    """DAF stations (n_stations, 2) on the centreline: one station or interior span points."""
    s = study.study
    if s.daf_over == "span":
        x = np.linspace(0.0, span_m, s.span_stations + 2)[1:-1]
    else:
        x = np.array([s.station_m if s.station_m is not None and s.station_m < span_m
                      else span_m / 2.0])
    return np.column_stack([x, np.zeros_like(x)])


def beam_cell_bridge(study: StudyFile, span_m: float | None = None,
                     n_modes: int | None = None) -> CellBridge:
    """The analytical beam of a cell with the study's stations as one pooled DAF channel."""
    s = study.study
    L = study.bridge.span_m if span_m is None else float(span_m)
    bridge = make_bridge(study.bridge, span_m, n_modes)
    st = daf_stations(study, L)
    if s.static == "closed_form":
        infl = ss_point_influence(L, bridge_properties(study.bridge, span_m)[0], st, s.response)
    else:
        at = (bridge.vertical(st[:, 0], st[:, 1]) if s.response == "deflection"
              else bridge.moment(st[:, 0])).T
        infl = _modal_point_influence(bridge, at)
    return CellBridge(bridge, L, [L], float(bridge.frequencies_hz[0]), st,
                      tuple(f"x{x:g}" for x in st[:, 0]), None, infl, per_channel=False)


def _modal_point_influence(bridge: ModalBridge, at_channels: np.ndarray) -> Callable:
    """Static influence ``(x, y) -> (n, n_ch)`` from per-mode channel values (n_modes, n_ch)."""
    omega = bridge.omega

    def influence(x, y):
        return modal_influence(at_channels, bridge.vertical(x, y).T, omega)

    return influence


# ------------------------------------------------------------------------------ vehicles
def make_vehicle(spec, n_batch: int, overrides: dict | None = None, mass_factor: float = 1.0):
    """Batched VBI vehicle: ``n_batch`` identical members (one per sample), with the cell's
    overrides and its mass factor on the sprung masses (:func:`fe_update.scenario.build_vehicle`)."""
    overrides = dict(overrides or {})
    if mass_factor != 1.0:
        for key in mass_keys(spec):
            overrides[key] = np.asarray(getattr(spec, key), float) * mass_factor
    return build_vehicle(spec, n_batch, overrides)


# ------------------------------------------------------------------------------ one cell
@dataclass(frozen=True)
class CellSetup:
    """Everything of a cell but its samples: bridge, one-member vehicle, road spec, speed,
    lane and direction, time step, output points, static crawl peaks per channel."""

    cb: CellBridge
    vehicle: object
    road: object
    speed_m_s: float
    lane_y_m: float
    direction: int
    dt_s: float
    outputs_xy: np.ndarray
    static_peak: np.ndarray
    keep_response: bool


def _static_peaks(cb: CellBridge, vehicle, lane_y_m: float, direction: int,
                  n_positions: int) -> np.ndarray:
    """Peak static crawl response (n_ch,) of the vehicle's static wheel loads; a vehicle
    driving towards -x crawls over the mirrored bridge with mirrored lateral offsets."""
    L = cb.length_m

    def infl(x, y):
        return cb.influence(L - x if direction == -1 else x, y)

    crawl = wheel_static_crawl(infl, vehicle.static_load_N[:1], vehicle.wheel_offset_m,
                               direction * vehicle.wheel_y_m, L, lane_y_m, n_positions)
    return crawl.response[0].max(axis=0)


def cell_setup(study: StudyFile, cb: CellBridge, *, vehicle_spec=None, speed_kmh=None,
               settlement_m=None, road_class=None, mass_factor: float = 1.0,
               vehicle_overrides=None, lane_y_m=None, keep_response=False) -> CellSetup:
    """The cell's deterministic parts (see :class:`CellSetup`)."""
    vspec = vehicle_spec or study.vehicle
    vehicle = make_vehicle(vspec, 1, vehicle_overrides, mass_factor)
    update = {}
    if settlement_m is not None:
        update["settlement_depth_m"] = float(settlement_m)
    if road_class is not None:
        update["class_"] = road_class.upper()
    road = study.road.model_copy(update=update)
    speed = kmh_to_m_s(float(speed_kmh) if speed_kmh is not None
                       else vspec.speed_kmh or DEFAULT_SPEED_KMH)
    lane = float(vspec.lane_y_m if lane_y_m is None else lane_y_m)
    dt = time_step(study.solver, study.road, cb.bridge, vehicle, speed)
    outputs = cb.stations_xy
    if keep_response:
        L = cb.length_m
        outputs = np.vstack([outputs, [[L / 4, 0.0], [L / 2, 0.0], [3 * L / 4, 0.0]]])
    peaks = _static_peaks(cb, vehicle, lane, vspec.direction, study.study.crawl_positions)
    return CellSetup(cb, vehicle, road, speed, lane, vspec.direction, dt, outputs, peaks,
                     keep_response)


def history_channels(n_outputs: int, n_wheels: int, n_moment_modes: int = 0,
                     n_kept_dofs: int = 0) -> int:
    """Histories a passage records per time step: 5 per output station, 2 per wheel, the
    modal coordinates of a moment response, 3 per vehicle DOF of a kept response."""
    return 5 * n_outputs + 2 * n_wheels + n_moment_modes + 3 * n_kept_dofs


def _chunk_size(setup: CellSetup, n_samples: int) -> int:
    """Samples per VBI batch so that the recorded histories stay within the memory budget."""
    p = setup.cb.length_m + setup.vehicle.length_m + setup.road.run_up_m()
    n_steps = p / (setup.speed_m_s * setup.dt_s) + 2
    moment = setup.cb.bridge.n_modes if setup.cb.moment_modes is not None else 0
    per_channel = history_channels(setup.outputs_xy.shape[0], setup.vehicle.n_wheels, moment,
                                   setup.vehicle.n_dof if setup.keep_response else 0)
    return int(np.clip(MEMORY_BUDGET_BYTES // (8 * n_steps * per_channel), 1, n_samples))


def _run_chunk(setup: CellSetup, study: StudyFile, bank: RoadBank | None, samples: range):
    """Peaks (n, n_ch), loss of contact (n,) and the VBI response of samples ``samples``."""
    cb = setup.cb
    road = cell_road(bank, setup.road, cb.length_m, cb.spans_m, setup.vehicle.length_m,
                     samples, setup.direction)
    n = len(samples) if road.n_batch > 1 else 1
    st = VBIStepper(cb.bridge, setup.vehicle.take(np.zeros(n, int)), road, setup.speed_m_s,
                    setup.lane_y_m, setup.direction, setup.dt_s, setup.outputs_xy,
                    setup.road.run_up_m())
    resp = st.simulate(record_vehicle=setup.keep_response,
                       record_modal=cb.moment_modes is not None)
    n_ch = cb.stations_xy.shape[0]
    if cb.moment_modes is not None and study.study.response == "moment":
        field_ = resp.modal_q @ cb.moment_modes.T
    else:
        field_ = (resp.disp_m if study.study.response == "deflection" else resp.moment_Nm)
        field_ = field_[:, :, :n_ch]
    window = resp.time_s >= -1e-12
    return field_[:, window].max(axis=1), np.any(resp.loss_of_contact, axis=1), resp


class _Histories:
    """Running ensemble statistics of the figure histories of a cell (keep_response)."""

    def __init__(self):
        self.stats: dict[str, StreamingEnsemble] = {}
        self.midspan: list[np.ndarray] = []

    def add(self, resp) -> None:
        t = resp.time_s
        fields = {"disp_m": resp.disp_m[:, :, -3:], "vel_m_s": resp.vel_m_s[:, :, -3:],
                  "acc_m_s2": resp.acc_m_s2[:, :, -3:], "contact_N": resp.contact_N}
        labels = {"contact_N": resp.wheel_names}
        if resp.vehicle_disp is not None and resp.vehicle_disp.shape[2]:
            fields.update(vehicle_disp=resp.vehicle_disp, vehicle_vel=resp.vehicle_vel,
                          vehicle_acc=resp.vehicle_acc)
            labels.update(dict.fromkeys(("vehicle_disp", "vehicle_vel", "vehicle_acc"),
                                        resp.dof_names))
        for name, x in fields.items():
            if name not in self.stats:
                self.stats[name] = StreamingEnsemble(t, labels.get(name, ("L/4", "L/2", "3L/4")))
            self.stats[name].add(x)
        self.midspan.append(resp.disp_m[:, t >= 0, -2].max(axis=1))

    def result(self) -> tuple[dict[str, EnsembleStatistics], np.ndarray]:
        return ({k: v.result() for k, v in self.stats.items()}, np.concatenate(self.midspan))


def run_cell(study: StudyFile, bank, *, cell_bridge: CellBridge | None = None,
             span_m: float | None = None, n_modes: int | None = None,
             keep_response: bool = False, params: dict | None = None, **cell) -> CellResult:
    """One Monte Carlo cell: ``study.samples`` road samples of ``bank`` (a
    :class:`~fe_update.daf.roads.RoadBank`, or a numpy Generator for a cell of its own)
    streamed in chunks, DAF statistics per channel. ``cell``: the settings of
    :func:`cell_setup` (vehicle_spec, speed_kmh, settlement_m, road_class, mass_factor,
    vehicle_overrides, lane_y_m)."""
    cb = cell_bridge or beam_cell_bridge(study, span_m, n_modes)
    setup = cell_setup(study, cb, keep_response=keep_response, **cell)
    bank = _as_bank(bank, study, cb, setup)
    n = study.study.samples
    step = _chunk_size(setup, n)
    peaks, loss, hist = [], [], _Histories() if keep_response else None
    for start in range(0, n, step):
        p, lost, resp = _run_chunk(setup, study, bank, range(start, min(start + step, n)))
        peaks.append(p)
        loss.append(lost)
        if hist is not None:
            hist.add(resp)
        if bank is None:  # a smooth road: every sample is the same passage
            peaks[-1] = np.repeat(p, n, axis=0)
            loss[-1] = np.repeat(lost, n)
            break
    return _cell_result(cb, setup, np.concatenate(peaks), np.concatenate(loss), hist, params)


def _as_bank(bank, study: StudyFile, cb: CellBridge, setup: CellSetup) -> RoadBank | None:
    """The road bank of a cell: the study's, or one from a Generator on the cell's grid."""
    if not study.road.rough:
        return None
    if isinstance(bank, RoadBank):
        return bank
    seed = np.random.SeedSequence(int(bank.integers(2**63)))
    return road_bank(setup.road, seed, cb.length_m, setup.vehicle.length_m)


def _cell_result(cb: CellBridge, setup: CellSetup, peaks, loss, hist, params) -> CellResult:
    static = setup.static_peak
    if np.any(~(static > 0)):
        raise ValueError(f"DAF: static peak {static} must be > 0 (positive deflection / sagging "
                         "moment); check the station lies on the bridge")
    if cb.per_channel:
        ratios = peaks / static
        gov = int(np.argmax(static))
        channel = {lab: daf_statistics(ratios[:, i]) for i, lab in enumerate(cb.labels)}
        daf, peak, dyn = channel[cb.labels[gov]], float(static[gov]), peaks[:, gov]
    else:
        peak = float(static.max())
        dyn = peaks.max(axis=1)
        daf, channel = daf_statistics(dyn / peak), {}
    histories, midspan = hist.result() if hist is not None else ({}, None)
    n_steps = next(iter(histories.values())).time_s.size if histories else 0
    return CellResult(
        params=dict(params or {}), span_m=cb.length_m if len(cb.spans_m) == 1 else
        max(cb.spans_m), f1_hz=cb.f1_hz, static_peak=peak, dynamic_peak_mean=float(dyn.mean()),
        daf=daf, loss_of_contact=float(np.mean(loss)), channel_daf=channel,
        histories=histories, midspan_peaks=midspan, n_steps=n_steps, dt_s=setup.dt_s)
