"""Offline evaluation of goal predictors on labelled movements, and the labelled sets.

Predictors (:class:`PredictorSpec`: a controller method and its parameters) are stepped
over recorded movements with :func:`lfdassist.assist.replay` and scored against each
movement's true goal (:mod:`lfdassist.evaluate._metrics` defines every score);
:func:`evaluate` gives the table, the curves over the fraction observed and the
calibration; :func:`write_evaluation` writes them as markdown, JSON and figures. The
sets the project makes itself (simulated users on direct control, the demonstrator's
recordings, the LASA handwriting data) come from :func:`build_sets`. ``docs/evaluation.md``
describes all of it.
"""

from lfdassist.evaluate._data import (
    LABEL_COLUMNS,
    SET_FILE,
    SET_FORMAT,
    EvalSet,
    Movement,
    check_movement,
    movements_from_log,
    read_set,
    slice_trajectory,
    write_set,
)
from lfdassist.evaluate._demo_set import demonstration_set, recorded_layouts
from lfdassist.evaluate._lasa_set import LASA_ANGLES, lasa_set, lasa_shapes
from lfdassist.evaluate._metrics import (
    CURVE_METRICS,
    FLOOR,
    TIE,
    MovementScores,
    calibration_table,
    expected_calibration_error,
    fractions,
    movement_curves,
    row_weights,
    score_movement,
    top_credit,
    top_goal,
)
from lfdassist.evaluate._report import (
    REPORT_FILES,
    summary_markdown,
    summary_rich,
    summary_table,
    write_evaluation,
)
from lfdassist.evaluate._run import SUMMARY_COLUMNS, Evaluation, evaluate, predict_movement
from lfdassist.evaluate._sets import SET_KINDS, build_sets, find_sets, read_sets
from lfdassist.evaluate._sim_sets import position_skills, simulated_sets, subtask_movements
from lfdassist.evaluate._spec import (
    DEFAULT_PREDICTORS,
    PredictorSpec,
    parse_predictor,
)

__all__ = [
    "CURVE_METRICS",
    "DEFAULT_PREDICTORS",
    "FLOOR",
    "LABEL_COLUMNS",
    "LASA_ANGLES",
    "REPORT_FILES",
    "SET_FILE",
    "SET_FORMAT",
    "SET_KINDS",
    "SUMMARY_COLUMNS",
    "TIE",
    "EvalSet",
    "Evaluation",
    "Movement",
    "MovementScores",
    "PredictorSpec",
    "build_sets",
    "calibration_table",
    "check_movement",
    "demonstration_set",
    "evaluate",
    "expected_calibration_error",
    "find_sets",
    "fractions",
    "lasa_set",
    "lasa_shapes",
    "movement_curves",
    "movements_from_log",
    "parse_predictor",
    "position_skills",
    "predict_movement",
    "read_set",
    "read_sets",
    "recorded_layouts",
    "row_weights",
    "score_movement",
    "simulated_sets",
    "slice_trajectory",
    "subtask_movements",
    "summary_markdown",
    "summary_rich",
    "summary_table",
    "top_credit",
    "top_goal",
    "write_evaluation",
    "write_set",
]
