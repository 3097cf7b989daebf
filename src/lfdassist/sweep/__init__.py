"""Sweeps: a grid of studies over settings and method parameters, on one executor."""

from lfdassist.sweep._figures import MEASURES, parameter_plot
from lfdassist.sweep._grid import (
    MAX_CELLS,
    MAX_SWEEP_TRIALS,
    SETTINGS,
    SweepCell,
    SweepGrid,
    grid_from_dict,
    read_grid,
)
from lfdassist.sweep._sensitivity import PAPER_RATIOS, sensitivity_plot, sensitivity_table
from lfdassist.sweep._sweep import SweepOutcome, check_ray_address, run_sweep
from lfdassist.sweep._table import SETTING_COLUMNS, parameter_column, sweep_table

__all__ = [
    "MAX_CELLS",
    "MAX_SWEEP_TRIALS",
    "MEASURES",
    "PAPER_RATIOS",
    "SETTINGS",
    "SETTING_COLUMNS",
    "SweepCell",
    "SweepGrid",
    "SweepOutcome",
    "check_ray_address",
    "grid_from_dict",
    "parameter_column",
    "parameter_plot",
    "read_grid",
    "run_sweep",
    "sensitivity_plot",
    "sensitivity_table",
    "sweep_table",
]
