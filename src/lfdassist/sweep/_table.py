"""The sweep's table: one row per cell, population and method, with the cell's settings.

The measures are the study's own summary (:func:`lfdassist.study.summary_table`) of each
cell's trials; this module only puts the cells side by side.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from lfdassist.study import StudyConfig

__all__ = ["SETTING_COLUMNS", "parameter_column", "sweep_table"]

SETTING_COLUMNS = (
    *("cell", "users", "trials", "methods", "populations", "backend", "seed", "max_time"),
    "skills",
)
"""The columns of a cell's settings, before its method parameters (``METHOD.NAME``)."""


def parameter_column(parameter: str) -> str:
    """The column of the sweep table that holds a swept parameter's value in each row.

    A swept ``population`` is the row's own population; everything else is the setting.
    """
    return "population" if parameter == "population" else parameter


def sweep_table(cells: Sequence[tuple[str, StudyConfig, pd.DataFrame]]) -> pd.DataFrame:
    """The sweep's rows from each cell's name, settings and summary table.

    Parameters
    ----------
    cells : sequence of (str, StudyConfig, pandas.DataFrame)
        Per cell: its name, its settings and its summary
        (:func:`lfdassist.study.summary_table`, one row per population and method).

    Returns
    -------
    pandas.DataFrame
        The setting columns (:data:`SETTING_COLUMNS`), one ``METHOD.NAME`` column per
        method parameter that any cell sets (numbers as floats when every cell's value is
        a number, else text; empty where a cell leaves it at its default), then the
        summary's columns.
    """
    params = sorted({f"{m}.{k}" for _, c, _ in cells for m, p in c.params.items() for k in p})
    params += sorted({f"user.{k}" for _, c, _ in cells for k in c.user})
    frames = []
    for name, config, summary in cells:
        settings: dict[str, object] = {
            "cell": name,
            "users": config.users,
            "trials": config.trials,
            "methods": ",".join(config.methods),
            "populations": ",".join(config.populations),
            "backend": config.backend,
            "seed": config.seed,
            "max_time": config.max_time,
            "skills": config.skills or "shipped",
        }
        settings |= {key: _param({**config.params, "user": config.user}, key) for key in params}
        frame = summary.copy()
        for i, (column, value) in enumerate(settings.items()):
            frame.insert(i, column, [value] * len(frame))
        frames.append(frame)
    table = pd.concat(frames, ignore_index=True)
    for key in params:
        values = table[key].astype(object)
        if values.map(lambda v: _missing(v) or _is_number(v)).all():
            table[key] = values.map(lambda v: np.nan if _missing(v) else float(v)).astype(float)
        else:
            table[key] = values.map(lambda v: "" if _missing(v) else str(v))
    return table


def _param(params: Mapping[str, Mapping[str, object]], key: str) -> object:
    method, _, name = key.partition(".")
    return params.get(method, {}).get(name)


def _missing(value: object) -> bool:
    return value is None or (isinstance(value, float) and np.isnan(value))


def _is_number(value: object) -> bool:
    return isinstance(value, int | float | np.number) and not isinstance(value, bool)
