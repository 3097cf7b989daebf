"""The evaluation harness: metrics on hand-built beliefs, the sets, the command line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.cli import main
from lfdassist.errors import DataFileError, InvalidInputError
from lfdassist.evaluate import (
    FLOOR,
    EvalSet,
    Movement,
    PredictorSpec,
    calibration_table,
    demonstration_set,
    evaluate,
    expected_calibration_error,
    lasa_set,
    movement_curves,
    movements_from_log,
    parse_predictor,
    read_set,
    score_movement,
    simulated_sets,
    top_credit,
    top_goal,
    write_set,
)
from lfdassist.goals import Goal
from lfdassist.io import Trajectory, write_goals, write_table, write_trajectory
from lfdassist.skills import DATA, SKILL_TARGETS, read_demonstrations
from lfdassist.spatial import Pose

# A belief over two goals, the true one first, one row per second.
T = np.arange(5.0)
P = np.array([[0.5, 0.5], [0.2, 0.8], [0.7, 0.3], [0.9, 0.1], [0.6, 0.4]])


def test_scores_of_a_hand_built_belief() -> None:
    s = score_movement(T, P, 0)
    assert s.duration == 4.0 and s.rows == 5
    # Credit per row: tie 1/2, wrong, right, right (the last row has no weight).
    assert s.top1 == pytest.approx((0.5 + 0 + 1 + 1) / 4)
    assert s.changes == 1  # goal 1 -> goal 0; the tie at the start is no top goal
    assert s.t_stay == 2.0 and s.stay_fraction == 0.5 and not s.ends_wrong
    nll = (math.log(2) + math.log(5) - math.log(0.7) - math.log(0.9)) / 4
    assert s.nll == pytest.approx(nll, abs=1e-12)
    assert s.brier == pytest.approx((0.5 + 1.28 + 0.18 + 0.02) / 4, abs=1e-12)
    assert s.final_p_true == 0.6


def test_a_movement_that_ends_wrong_stays_for_its_whole_duration() -> None:
    s = score_movement(T, P[:, ::-1], 0)
    assert s.ends_wrong and s.t_stay == 4.0 and s.stay_fraction == 1.0
    assert s.top1 == pytest.approx((0.5 + 1) / 4)
    right_from_start = score_movement(T, np.tile([0.9, 0.1], (5, 1)), 0)
    assert right_from_start.t_stay == 0.0 and right_from_start.changes == 0


def test_rows_are_weighted_by_the_time_they_hold_and_the_log_is_floored() -> None:
    t = np.array([0.0, 1.0, 3.0])
    p = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 1.0]])
    s = score_movement(t, p, 0)
    assert s.top1 == pytest.approx(1 / 3)
    assert s.nll == pytest.approx(2 / 3 * -math.log(FLOOR))
    assert score_movement(t, p, 0, floor=1e-3).nll == pytest.approx(2 / 3 * -math.log(1e-3))
    assert s.brier == pytest.approx(2 / 3 * 2.0)


def test_ties_share_the_credit_and_have_no_top_goal() -> None:
    p = np.array([[1 / 3, 1 / 3, 1 / 3], [0.4, 0.4, 0.2], [0.1, 0.2, 0.7]])
    assert top_credit(p, 0).tolist() == pytest.approx([1 / 3, 0.5, 0.0])
    assert top_goal(p).tolist() == [-1, -1, 2]


def test_curves_over_the_fraction_observed() -> None:
    c = movement_curves(T, P, 0, [0.0, 0.25, 0.5, 0.75, 1.0])
    assert c["top1"].tolist() == [0.5, 0.0, 1.0, 1.0, 1.0]
    assert c["p_true"].tolist() == [0.5, 0.2, 0.7, 0.9, 0.6]
    assert c["changes"].tolist() == [0, 0, 1, 1, 1]
    assert c["stayed"].tolist() == [0, 0, 1, 1, 1]
    assert c["nll"][1] == pytest.approx(math.log(5))
    assert c["brier"][1] == pytest.approx(1.28)


def test_calibration_table_and_its_error() -> None:
    table = calibration_table([0.95, 0.95, 0.55, 0.15, 1.0], [1, 0, 1, 0, 1], bins=10)
    assert table["count"].tolist() == [0, 1, 0, 0, 0, 1, 0, 0, 0, 3]
    last = table.iloc[9]
    assert last["confidence"] == pytest.approx(2.9 / 3) and last["accuracy"] == pytest.approx(2 / 3)
    assert np.isnan(table.iloc[0]["accuracy"])
    gap = 3 / 5 * abs(2 / 3 - 2.9 / 3) + 1 / 5 * 0.45 + 1 / 5 * 0.15
    assert expected_calibration_error(table) == pytest.approx(gap)
    weighted = calibration_table([0.95, 0.95], [1, 0], [3.0, 1.0], bins=2)
    assert weighted.iloc[1]["accuracy"] == pytest.approx(0.75)


def test_predictor_specs() -> None:
    spec = parse_predictor("traj=dmp:predictor=trajectory,rationality=2")
    assert (spec.label, spec.method) == ("traj", "dmp")
    assert spec.params == {"predictor": "trajectory", "rationality": 2.0}
    assert parse_predictor(spec.text) == spec
    assert parse_predictor("distance") == PredictorSpec("distance", "distance")
    assert parse_predictor("hindsight:preset=additive").label == "hindsight-presetadditive"
    for bad in ("=dmp", "x=dmp:foo", "x=dmp:a=1,a=2", "a b=dmp", ""):
        with pytest.raises(InvalidInputError, match="--predictor"):
            parse_predictor(bad)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        # The DMP controller's default predictor is the trajectory one: not "cosine".
        (
            "cosine=dmp",
            "label 'cosine' names the DMP controller's predictor 'cosine', but the "
            "parameters select 'trajectory'; give dmp:predictor=cosine or another label",
        ),
        ("cosine=dmp:preset=paper", "the parameters select 'trajectory'"),
        ("trajectory=dmp:predictor=cosine", "the parameters select 'cosine'"),
        ("promp=hindsight", "predictor 'promp', but the predictor runs 'hindsight'"),
        ("dmp=hindsight", "label 'dmp' names the method 'dmp', but the predictor runs 'hindsight'"),
        ("Distance=dmp", "label 'Distance' names the method 'distance'"),
    ],
)
def test_a_label_that_names_another_predictor_is_refused(text: str, message: str) -> None:
    with pytest.raises(InvalidInputError) as error:
        parse_predictor(text)
    assert str(error.value).startswith(f"--predictor {text!r}: predictor label ")
    assert message in str(error.value) and "\n" not in str(error.value)


def test_a_label_that_names_its_own_predictor_is_kept() -> None:
    cosine = parse_predictor("cosine=dmp:predictor=cosine")
    assert (cosine.label, cosine.method, cosine.params) == (
        "cosine",
        "dmp",
        {"predictor": "cosine"},
    )
    assert parse_predictor("trajectory=dmp").label == "trajectory"  # the default predictor
    assert parse_predictor("hindsight=hindsight:preset=additive").label == "hindsight"
    with pytest.raises(InvalidInputError, match="names the method 'hindsight'"):
        PredictorSpec("hindsight", "distance")


def _approach(goal: np.ndarray, n: int = 101, dim: int = 2) -> Trajectory:
    """A straight push from the origin towards ``goal`` at 0.1 m/s, 100 Hz."""
    t = np.arange(n) * 0.01
    direction = goal / np.linalg.norm(goal)
    position = np.outer(0.1 * t, direction)
    return Trajectory(t, position, twist=np.tile(0.1 * direction, (n, 1)))


def test_evaluate_a_real_predictor_on_a_straight_approach() -> None:
    goals = (Goal("a", Pose([0.3, 0.0])), Goal("b", Pose([0.0, 0.3])))
    log = _approach(np.array([0.3, 0.0]))
    evalset = EvalSet(
        "line", (Movement("m", log, goals, "a"), Movement("n", log, goals[::-1], "a"))
    )
    ev = evaluate([evalset], [PredictorSpec("near", "distance")], points=11)
    row = ev.summary.iloc[0]
    # Equidistant at the start (a tie: half credit for 0.01 s), then a is nearer.
    assert row["top1"] == pytest.approx(0.995)
    assert row["changes"] == 0 and row["ends_wrong"] == 0
    assert row["t_stay_s"] == pytest.approx(0.01)
    assert row["final_top1"] == 1.0
    curve = ev.curves[ev.curves["predictor"] == "near"]
    assert curve["observed"].tolist() == pytest.approx(np.linspace(0, 1, 11).tolist())
    assert curve["top1"].tolist() == [0.5] + [1.0] * 10
    assert ev.movements["movement"].tolist() == ["m", "n"]
    # The belief is the same whatever the order of the goals.
    assert ev.movements["nll"].iloc[0] == pytest.approx(ev.movements["nll"].iloc[1], abs=1e-12)


@pytest.mark.slow
def test_sets_are_also_scored_per_tag_from_the_same_predictions() -> None:
    goals = (Goal("a", Pose([0.3, 0.0])), Goal("b", Pose([0.0, 0.3])))
    to_a, to_b = _approach(np.array([0.3, 0.0])), _approach(np.array([0.0, 0.3]))
    movements = (
        Movement("m1", to_a, goals, "a", tags={"side": "x"}),
        Movement("m2", to_b, goals, "b", tags={"side": "y"}),
        Movement("m3", to_b, goals, "a", tags={"side": "x"}),
    )
    specs = [PredictorSpec("near", "distance"), PredictorSpec("hs", "hindsight")]
    ev = evaluate([EvalSet("s", movements)], specs, by="side")
    assert ev.summary[["set", "predictor"]].values.tolist() == [
        ["s", "near"],
        ["s", "hs"],
        ["s/x", "near"],
        ["s/x", "hs"],
        ["s/y", "near"],
        ["s/y", "hs"],
    ]
    near = ev.summary[ev.summary["predictor"] == "near"].set_index("set")
    per = ev.movements[ev.movements["predictor"] == "near"].set_index("movement")["top1"]
    assert near.loc["s/x", "top1"] == pytest.approx((per["m1"] + per["m3"]) / 2)
    assert near.loc["s/y", "movements"] == 1 and near.loc["s/x", "ends_wrong"] == 1
    assert near.loc["s", "top1"] == pytest.approx(per.mean())
    untagged = EvalSet("s", (*movements, Movement("m4", to_a, goals, "a")))
    with pytest.raises(InvalidInputError, match="movement 'm4' has no tag 'side'"):
        evaluate([untagged], specs, by="side")
    assert evaluate([EvalSet("s", movements)], specs, by="user").summary["set"].unique() == ["s"]


def _labelled_log(tmp_path: Path, labels: list[str], twist: bool = True) -> Path:
    log = _approach(np.array([0.3, 0.0]), n=len(labels))
    frame = pd.DataFrame({"t": log.t, "x": log.position[:, 0], "y": log.position[:, 1]})
    if twist:
        assert log.twist is not None
        frame["vx"], frame["vy"] = log.twist[:, 0], log.twist[:, 1]
    frame["intended"] = labels
    path = tmp_path / "log.csv"
    write_table(frame, path)
    return path


def test_per_row_labels_cut_a_log_into_movements(tmp_path: Path) -> None:
    goals = tmp_path / "goals.json"
    write_goals([Goal("a", Pose([0.3, 0.0])), Goal("b", Pose([0.0, 0.3]))], goals)
    found = movements_from_log(_labelled_log(tmp_path, ["a"] * 4 + ["b"] * 6), goals)
    assert [(m.name, m.intended, len(m.log)) for m in found] == [
        ("log-1", "a", 4),
        ("log-2", "b", 6),
    ]
    assert found[1].log.t[0] == pytest.approx(0.04)
    whole = movements_from_log(_labelled_log(tmp_path, ["a"] * 10), goals, intended="b")
    assert [(m.intended, len(m.log)) for m in whole] == [("b", 10)]


def test_bad_input_is_one_line_naming_the_file_and_row(tmp_path: Path) -> None:
    goals = tmp_path / "goals.json"
    write_goals([Goal("a", Pose([0.3, 0.0])), Goal("b", Pose([0.0, 0.3]))], goals)
    log = _labelled_log(tmp_path, ["a"] * 3 + ["cup"] + ["a"] * 3)
    with pytest.raises(DataFileError, match=r"log\.csv: row 4: goal 'cup' is not among the goals"):
        movements_from_log(log, goals)
    with pytest.raises(DataFileError, match=r"log\.csv: missing user twist columns"):
        movements_from_log(_labelled_log(tmp_path, ["a"] * 5, twist=False), goals)
    goals3 = tmp_path / "goals3.json"
    write_goals([Goal("a", Pose([0.3, 0.0, 0.1]))], goals3)
    with pytest.raises(
        DataFileError, match=r"goals3\.json: goal 'a' is 3-D, but .*log\.csv is 2-D"
    ):
        movements_from_log(_labelled_log(tmp_path, ["a"] * 5), goals3)
    with pytest.raises(DataFileError, match=r"rows 3-3: goal 'b' labels fewer than 2 rows"):
        movements_from_log(_labelled_log(tmp_path, ["a", "a", "b", "a"]), goals)


def test_a_set_round_trips_through_its_folder(tmp_path: Path) -> None:
    goals = (Goal("a", Pose([0.3, 0.0])), Goal("b", Pose([0.0, 0.3])))
    log = _approach(np.array([0.0, 0.3]))
    original = EvalSet("s", (Movement("m1", log, goals, "b", tags={"k": 1}),), description="d")
    write_set(original, tmp_path / "s")
    back = read_set(tmp_path / "s")
    assert back.name == "s" and back.description == "d"
    m = back.movements[0]
    assert (m.name, m.intended, dict(m.tags), [g.name for g in m.goals]) == (
        "m1",
        "b",
        {"k": 1},
        ["a", "b"],
    )
    assert np.array_equal(m.log.position, log.position) and m.log.twist is not None
    manifest = json.loads((tmp_path / "s" / "set.json").read_text())
    manifest["movements"][0]["intended"] = "c"
    (tmp_path / "s" / "set.json").write_text(json.dumps(manifest))
    with pytest.raises(DataFileError, match=r"goal 'c' is not among the goals of .*goals/"):
        read_set(tmp_path / "s")


def test_simulated_sets_cut_direct_control_trials_per_subtask() -> None:
    pose, position = simulated_sets(users=1, trials=1, populations=["expert"])
    assert (pose.name, position.name) == ("sim-expert-pose", "sim-expert-position")
    subtasks = [m.tags["subtask"] for m in pose.movements]
    assert subtasks == ["reach", "pour", "return"]
    expected = {"reach": ("bottle", 3), "pour": ("bowl", 2), "return": ("bottle_spot", 3)}
    for full, flat in zip(pose.movements, position.movements, strict=True):
        name, count = expected[str(full.tags["subtask"])]
        assert full.intended == name and len(full.goals) == count
        assert full.log.has_orientation and not flat.log.has_orientation
        assert np.array_equal(full.log.t, flat.log.t)
        assert flat.skill is not None and not flat.skill.has_orientation
        assert full.skill is not None and full.skill.has_orientation
        assert full.log.twist is not None
        # The movement runs from the first to the last row with user input.
        assert np.any(full.log.twist[0] != 0) and np.any(full.log.twist[-1] != 0)


@pytest.mark.slow
def test_the_demonstrations_become_a_set_with_held_out_skills() -> None:
    evalset = demonstration_set()
    demos = read_demonstrations(DATA / "demos")
    assert len(evalset.movements) == sum(len(v) for v in demos.values())
    for m in evalset.movements:
        skill = str(m.tags["subtask"])
        assert m.intended == SKILL_TARGETS[skill]
        k = int(m.tags["demo"]) - 1
        others = [d.duration for j, d in enumerate(demos[skill]) if j != k]
        assert m.skill is not None and m.skill.duration == pytest.approx(np.mean(others))
    assert evalset.movements[0].tags["layout"] == "paper"


def test_lasa_movements_have_equidistant_distractors_and_held_out_skills() -> None:
    evalset = lasa_set(["Angle"])
    assert len(evalset.movements) == 7
    durations = []
    for m in evalset.movements:
        start, end = m.log.position[0], m.log.position[-1]
        true = m.goals[m.true_index].pose.position
        assert np.allclose(true, end)
        offsets = [g.pose.position - start for g in m.goals]
        assert np.allclose(np.linalg.norm(offsets, axis=1), np.linalg.norm(end - start))
        cos = [np.dot(o, end - start) / np.dot(end - start, end - start) for o in offsets]
        assert sorted(cos) == pytest.approx([np.cos(np.pi / 4)] * 2 + [1.0])
        assert np.allclose(np.diff(m.log.t), 0.01)
        durations.append(m.log.duration)
    for k, m in enumerate(evalset.movements):
        assert m.skill is not None and not m.skill.has_orientation
        others = [d for j, d in enumerate(durations) if j != k]
        assert m.skill.duration == pytest.approx(np.mean(others), abs=0.011)


@pytest.mark.slow
def test_cli_builds_a_set_and_evaluates_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sets, out = tmp_path / "sets", tmp_path / "report"
    assert main(["evaluate", "sets", "--out", str(sets), "--kinds", "lasa", "--lasa", "Angle"]) == 0
    assert "lasa: 7 movements" in capsys.readouterr().out
    args = ["evaluate", "run", "--set", str(sets), "--predictor", "cos=dmp"]
    assert main([*args, "--predictor", "near=distance", "--out", str(out)]) == 0
    for name in ("evaluation.md", "evaluation.json", "movements.csv", "reliability.png"):
        assert (out / name).stat().st_size > 0
    report = json.loads((out / "evaluation.json").read_text())
    assert [r["predictor"] for r in report["summary"]] == ["cos", "near"]
    assert all(r["movements"] == 7 for r in report["summary"])
    assert len(report["curves"]["lasa"]["cos"]["top1"]) == 101
    assert "evaluate run --set" in report["command"]
    markdown = (out / "evaluation.md").read_text()
    near = next(r for r in report["summary"] if r["predictor"] == "near")
    assert f"| lasa | near | 7 | {near['top1']:.3f} |" in markdown
    movements = pd.read_csv(out / "movements.csv")
    assert movements.groupby("predictor")["top1"].mean()["near"] == pytest.approx(near["top1"])
    # Building again refuses to overwrite without --overwrite.
    assert main(["evaluate", "sets", "--out", str(sets), "--kinds", "lasa", "--lasa", "Angle"]) == 2
    assert "the set exists" in capsys.readouterr().err


def test_cli_bad_input_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    goals = tmp_path / "goals.json"
    write_goals([Goal("a", Pose([0.3, 0.0])), Goal("b", Pose([0.0, 0.3]))], goals)
    log = _labelled_log(tmp_path, ["a"] * 3 + ["cup"] * 3)
    assert main(["evaluate", "run", "--log", str(log), "--goals", str(goals)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert err.startswith("lfdassist: error: ") and "row 4: goal 'cup'" in err
    no_twist = tmp_path / "still.csv"
    write_trajectory(Trajectory(np.arange(3.0), np.zeros((3, 2))), no_twist)
    args = ["evaluate", "run", "--log", str(no_twist), "--goals", str(goals), "--intended", "a"]
    assert main(args) == 2
    assert "still.csv: missing user twist columns" in capsys.readouterr().err
    assert main(["evaluate", "run", "--set", str(tmp_path / "nothing")]) == 2
    assert "no set.json" in capsys.readouterr().err
    args = ["evaluate", "run", "--log", str(log), "--goals", str(goals), "--intended", "a"]
    assert main([*args, "--predictor", "x=dmp"]) == 2
    assert "predictor 'x' on " in capsys.readouterr().err
    assert main([*args, "--predictor", "cosine=dmp"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--predictor 'cosine=dmp': predictor label 'cosine'" in err
