#!/usr/bin/env python
"""Calibrate a bridge FE model from a field-test workbook, then identify the test truck.

    python update_model.py [WORKBOOK] [--model MODEL.toml] [--out DIR] [--modes N] [--seed S]
                           [--oma] [--skip-identify] [--particles N]

With no arguments it runs the shipped example (``field_data/example_bridge.xlsx`` with
``models/example_bridge.toml``) and writes ``reports/example_bridge/``. Bad input gives one
line and exit code 2. The same pipeline is ``fe-update update`` (updating only).
"""

import sys

from fe_update.cli.main_job import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
