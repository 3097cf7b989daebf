"""The simulated pilot study: protocol, runner, measures, statistics, figures and report."""

from lfdassist.study._calibrate import (
    CALIBRATION_TARGETS,
    CalibrationRow,
    CalibrationTarget,
    UserCalibration,
    calibrate_users,
    format_calibration,
)
from lfdassist.study._executor import Executor, LocalExecutor, TrialFailedError
from lfdassist.study._figures import belief_plot, box_plot
from lfdassist.study._metrics import TrialMetrics, angle_between, trial_metrics
from lfdassist.study._protocol import TrialSpec, method_orders, trial_plan
from lfdassist.study._ray import STORES, RayExecutor
from lfdassist.study._report import (
    PAPER_TABLE_I,
    hypotheses,
    markdown_table,
    summary_table,
    write_report,
)
from lfdassist.study._runner import (
    LOGS,
    TrialJob,
    TrialResult,
    completed_keys,
    run_jobs,
    run_trials,
)
from lfdassist.study._stats import BlockMode, FriedmanResult, block_matrix, friedman_conover
from lfdassist.study._study import (
    OpenStudy,
    StudyOutcome,
    check_config,
    open_study,
    run_study,
    study_plan,
)
from lfdassist.study._trial import (
    ENGINES,
    StudyConfig,
    compiled_methods,
    default_workers,
    run_study_trial,
)

__all__ = [
    "CALIBRATION_TARGETS",
    "ENGINES",
    "LOGS",
    "PAPER_TABLE_I",
    "STORES",
    "BlockMode",
    "CalibrationRow",
    "CalibrationTarget",
    "Executor",
    "FriedmanResult",
    "LocalExecutor",
    "OpenStudy",
    "RayExecutor",
    "StudyConfig",
    "StudyOutcome",
    "TrialFailedError",
    "TrialJob",
    "TrialMetrics",
    "TrialResult",
    "TrialSpec",
    "UserCalibration",
    "angle_between",
    "belief_plot",
    "block_matrix",
    "box_plot",
    "calibrate_users",
    "check_config",
    "compiled_methods",
    "completed_keys",
    "default_workers",
    "format_calibration",
    "friedman_conover",
    "hypotheses",
    "markdown_table",
    "method_orders",
    "open_study",
    "run_jobs",
    "run_study",
    "run_study_trial",
    "run_trials",
    "study_plan",
    "summary_table",
    "trial_metrics",
    "trial_plan",
    "write_report",
]
