"""Coupled vehicle-bridge time stepping (semi-analytical method: modal bridge + vehicle DOFs).

The pieces, each in its own module:

- :mod:`fe_update.vbi.passage` — the :class:`~fe_update.vbi.passage.Passage`: time grid, wheel
  positions, deck ordinates and road under the wheels, station ordinates and moments;
- :mod:`fe_update.vbi.system` — the :class:`~fe_update.vbi.system.CoupledSystem`: equations,
  Newmark constants, modal and vehicle blocks, wheel coupling, the named layout of the packed
  state;
- :mod:`fe_update.vbi.integrators` (Woodbury step loop), :mod:`fe_update.vbi.dense` (dense
  per-chunk path), :mod:`fe_update.vbi.shared` (shared-vehicle linear map) and
  :mod:`fe_update.vbi.particles` (sensor accelerations of many different vehicles), behind one
  interface (step / output / take / simulate).

:class:`VBIStepper` is the facade the callers use: it plans the passage, builds the system and
hands each whole-passage run to the integrator that suits the batch.

Wheels ride on the approach before and after the bridge (there the deck ordinate is zero and
only the road acts). The initial state is the static equilibrium of the coupled system on the
road at the start position (no initial transient). Loss of contact (a contact force <= 0 at
some step) is flagged per wheel; the contact stays linear (bilateral).
"""

from __future__ import annotations

import numpy as np

from fe_update.errors import InputError
from fe_update.vbi.bridge import ModalBridge
from fe_update.vbi.dense import DenseChunks
from fe_update.vbi.integrators import Integrator, StepLoop, VBIResponse
from fe_update.vbi.particles import ParticleBatch
from fe_update.vbi.passage import plan_passage
from fe_update.vbi.profile import RoadProfile
from fe_update.vbi.shared import SharedVehicleMap
from fe_update.vbi.system import BETA, GAMMA, CoupledSystem, StepOutput, VBIState
from fe_update.vbi.vehicles import VehicleModel, rigid_deck_frequencies_hz

__all__ = ["BETA", "GAMMA", "StepOutput", "VBIResponse", "VBIState", "VBIStepper",
           "default_time_step", "simulate"]

METHODS = ("auto", "steps", "dense")


def default_time_step(
    bridge: ModalBridge,
    vehicle: VehicleModel,
    speed_m_s: float,
    road_n_max: float | None = None,
    f_cap_hz: float = 100.0,
    min_steps: int = 400,
) -> float:
    """Default dt (s): 1/(20 f) with f the highest bridge or vehicle frequency up to f_cap_hz.

    Frequencies above f_cap_hz are not resolved: such modes respond quasi-statically (Newmark
    average acceleration stays stable and their static part is kept). With a roughness band up
    to road_n_max cycles/m the excitation
    frequency speed * n_max is resolved with 10 steps per period. At least min_steps steps over
    the bridge passage.
    """
    f = [float(x) for x in bridge.frequencies_hz if x <= f_cap_hz]
    f += [float(x) for x in np.ravel(rigid_deck_frequencies_hz(vehicle))]
    f_max = min(max(f), f_cap_hz) if f else f_cap_hz
    dt = 1.0 / (20.0 * f_max)
    if road_n_max:
        dt = min(dt, 1.0 / (10.0 * speed_m_s * road_n_max))
    return min(dt, bridge.length_m / speed_m_s / min_steps)


def choose_integrator(system: CoupledSystem, method: str = "auto") -> Integrator:
    """The whole-passage integrator for a method: 'steps' (the Woodbury step loop,
    memory-lean, best for large batches), 'dense' (per-step dense K_eff^-1 formed in chunks:
    fastest for one or a few passages; the shared-vehicle map when the batch shares its
    vehicle) or 'auto' (dense when the vehicle has DOFs and n_batch n^2 <= 2e4, or the batch
    shares its vehicle)."""
    nv, nb, n = system.vehicle.n_dof, system.n_batch, system.layout.n
    if method not in METHODS or (method == "dense" and nv == 0):
        raise InputError(
            f"simulate method = {method!r}: expected 'auto', 'steps' or "
            f"'dense' (dense needs vehicle DOFs)"
        )
    shared = nv > 0 and method != "steps" and system.shared_vehicle()
    if method == "auto":
        method = "dense" if nv > 0 and (shared or nb * n**2 <= 2e4) else "steps"
    if method == "steps":
        return StepLoop(system)
    return SharedVehicleMap(system) if shared else DenseChunks(system)


def _from_system(path: str, doc: str) -> property:
    """A read-only attribute of the facade taken from ``self.system`` along ``path``."""

    def get(self):
        obj = self.system
        for name in path.split("."):
            obj = getattr(obj, name)
        return obj

    return property(get, doc=doc)


class VBIStepper:
    """Newmark stepper of the coupled system for a batch of vehicles/roads (the facade).

    bridge : ModalBridge (common); vehicle : VehicleModel with n_batch members (per-member
    parameters); road : RoadProfile with n_batch or 1 member (broadcast); speed_m_s > 0 common;
    lane_y_m : lateral position of the vehicle centreline (m); direction +1 (towards +x) or -1;
    dt_s : time step (default :func:`default_time_step`); stations_xy : (n_stations, 2)
    output points (x, y) m, or (n_stations,) x on the centreline y = 0; approach_m : run-up
    before the entrance (m); free_vibration_s : time after the last wheel leaves.

    Time index k = 0..n_steps-1 at ``time_s[k]``; ``initial_state()`` is the state at k = 0 and
    ``step(state, k)`` advances it from k to k + 1. ``system`` is the coupled system,
    ``passage`` its geometry.
    """

    def __init__(
        self,
        bridge: ModalBridge,
        vehicle: VehicleModel,
        road: RoadProfile,
        speed_m_s: float,
        lane_y_m: float = 0.0,
        direction: int = 1,
        dt_s: float | None = None,
        stations_xy=(),
        approach_m: float = 0.0,
        free_vibration_s: float = 0.0,
        *,
        system: CoupledSystem | None = None,
    ):
        if system is None:
            if not speed_m_s > 0:
                raise InputError(f"vehicle speed = {speed_m_s} m/s: expected > 0")
            dt = float(dt_s) if dt_s else default_time_step(bridge, vehicle, speed_m_s)
            passage = plan_passage(bridge, vehicle, road, speed_m_s, lane_y_m, direction, dt,
                                   stations_xy, approach_m, free_vibration_s)
            system = CoupledSystem.of(bridge, vehicle, passage)
        self.system = system
        self._steps = StepLoop(system)

    @classmethod
    def of(cls, system: CoupledSystem) -> VBIStepper:
        """The facade over an existing coupled system."""
        return cls(system.bridge, system.vehicle, system.passage.road,
                   system.passage.speed_m_s, system=system)

    # -- what the callers read (from the system and its passage) ------------------------------
    passage = _from_system("passage", "the :class:`~fe_update.vbi.passage.Passage`")
    bridge = _from_system("bridge", "the ModalBridge")
    vehicle = _from_system("vehicle", "the VehicleModel batch")
    road = _from_system("passage.road", "the RoadProfile")
    time_s = _from_system("passage.time_s", "(n_steps,) s from the front wheel's entrance")
    n_steps = _from_system("passage.n_steps", "number of time levels")
    dt_s = _from_system("passage.dt_s", "time step, s")
    stations_xy = _from_system("passage.stations_xy_m", "(n_stations, 2) output points, m")
    n_batch = _from_system("n_batch", "batch members")

    def shared_vehicle(self) -> bool:
        return self.system.shared_vehicle()

    # -- new steppers from parts ---------------------------------------------------------------
    def with_vehicle(self, vehicle: VehicleModel, road: RoadProfile | None = None) -> VBIStepper:
        """Same bridge, path and time grid with other vehicle parameters (same model and wheel
        geometry) and optionally another road; reuses the deck ordinates."""
        passage = None
        if road is not None:
            passage = self.passage.with_road(road, rate=bool(np.any(vehicle.contact_c_Ns_m)))
        return VBIStepper.of(self.system.with_vehicle(vehicle, passage))

    def take(self, indices) -> VBIStepper:
        """Stepper over the selected batch members (vehicle and, if batched, road)."""
        return VBIStepper.of(self.system.take(indices))

    # -- stepping (the particle-filter API) ----------------------------------------------------
    def initial_state(self) -> VBIState:
        """Static equilibrium of the coupled system at k = 0."""
        return self.system.initial_state()

    def step(self, state: VBIState, k: int) -> tuple[VBIState, StepOutput]:
        """Advance the batch from time index k to k + 1 (Newmark average acceleration)."""
        return self._steps.step(state, k)

    def output(self, state: VBIState, k: int) -> StepOutput:
        """Station responses and contact forces of a state at time index k."""
        return self.system.output(state, k)

    def contact_forces(self, state: VBIState, k: int) -> np.ndarray:
        """Contact forces (n_batch, n_wheels) N, compression +, at time index k."""
        return self.system.contact_forces(state, k)

    # -- whole passage -------------------------------------------------------------------------
    def simulate(
        self, record_vehicle: bool = True, record_modal: bool = False, method: str = "auto"
    ) -> VBIResponse:
        """Run the whole passage for the batch; see :class:`VBIResponse` and
        :func:`choose_integrator` for the methods."""
        integrator = choose_integrator(self.system, method)
        return integrator.simulate(record_vehicle, record_modal)

    def sensor_accelerations(self, every: int = 1, members: int | None = None,
                             first: int = 0) -> np.ndarray:
        """Station accelerations (n_batch, n_levels, n_stations) m/s2, down +, at the levels
        first, first + every, ... of a batch of DIFFERENT vehicles (particles), by
        :class:`~fe_update.vbi.particles.ParticleBatch` (within round-off of the step loop);
        members: batch members per pass."""
        return ParticleBatch(self.system).accelerations(every, members, first)


def simulate(
    bridge: ModalBridge,
    vehicle: VehicleModel,
    road: RoadProfile,
    speed_m_s: float,
    stations_xy,
    lane_y_m: float = 0.0,
    direction: int = 1,
    dt_s: float | None = None,
    approach_m: float = 0.0,
    free_vibration_s: float = 0.0,
    record_vehicle: bool = True,
) -> VBIResponse:
    """One batched passage (convenience over :class:`VBIStepper`)."""
    return VBIStepper(
        bridge,
        vehicle,
        road,
        speed_m_s,
        lane_y_m,
        direction,
        dt_s,
        stations_xy,
        approach_m,
        free_vibration_s,
    ).simulate(record_vehicle=record_vehicle)
