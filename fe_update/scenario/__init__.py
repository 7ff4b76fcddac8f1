"""The validated specs of a VBI run and the one set of builders (see docs/architecture.md).

:mod:`.specs` declares the bridge, vehicle, road, solver and output tables once (ranges and
defaults); :mod:`.build` turns them into VBI objects; :mod:`.files` is the scenario file of
``fe-update simulate``. DAF study files (:mod:`fe_update.daf.study_file`) use the same specs.
"""

from fe_update.scenario.build import (
    build_bridge,
    build_road,
    build_vehicle,
    time_step,
    vehicle_from_keys,
    vehicle_spec,
)
from fe_update.scenario.files import Scenario, ScenarioRun, load_scenario, parse_scenario, prepare
from fe_update.scenario.specs import (
    BridgeSpec,
    OutputSpec,
    RoadSpec,
    SolverSpec,
    VehicleSpec,
)

__all__ = [
    "BridgeSpec",
    "OutputSpec",
    "RoadSpec",
    "Scenario",
    "ScenarioRun",
    "SolverSpec",
    "VehicleSpec",
    "build_bridge",
    "build_road",
    "build_vehicle",
    "load_scenario",
    "parse_scenario",
    "prepare",
    "time_step",
    "vehicle_from_keys",
    "vehicle_spec",
]
