"""A tiny simulated study: one user, one trial per method (README: "The simulated pilot study").

Runs the paper's three methods with one user of the ``direct`` population in the kinematic
world into ``small-study/`` (the same files as ``lfdassist study``) and prints the summary;
the study's stages and its progress bar go to stderr, as ``lfdassist study`` shows them.
"""

from __future__ import annotations

from lfdassist.study import StudyConfig, run_study


def main() -> None:
    """Three trials, one process; then the mean time and success per method."""
    config = StudyConfig(users=1, trials=1, populations=("direct",))
    # progress: the stages and a progress bar on stderr (the first time on a machine the
    # compiled loop compiles for a minute or more; without them that was a silent minute).
    outcome = run_study(config, "small-study", workers=1, progress=True, overwrite=True)
    for row in outcome.summary.to_dict("records"):
        print(
            f"{row['method']}: {row['time_s']:.1f} s, success {100 * row['success_rate']:.0f} %, "
            f"inputs {row['inputs']:.0f}"
        )
    print(f"wrote {len(outcome.trials)} trials -> small-study/report.md")


if __name__ == "__main__":
    main()
