"""Field-test workbook (.xlsx): safe reading, validation into typed objects, writing.

Contract: ``/work/shared/spec/field-workbook.md``.

>>> wb = read_workbook("field_data/example_bridge.xlsx")   # doctest: +SKIP
>>> wb.ambient.data.shape                                   # (n_samples, n_sensors), m/s2
"""

from fe_update.conventions import STANDARD_GRAVITY_M_S2 as STANDARD_GRAVITY
from fe_update.workbook.reader import read_sensors, read_workbook
from fe_update.workbook.schema import (
    FieldWorkbook,
    MeasuredModes,
    Profile,
    Record,
    Run,
    Sensor,
    Setup,
    TestInfo,
    Vehicle,
)
from fe_update.workbook.template import write_template
from fe_update.workbook.writer import write_workbook

__all__ = [
    "STANDARD_GRAVITY",
    "FieldWorkbook",
    "MeasuredModes",
    "Profile",
    "Record",
    "Run",
    "Sensor",
    "Setup",
    "TestInfo",
    "Vehicle",
    "read_sensors",
    "read_workbook",
    "write_template",
    "write_workbook",
]
