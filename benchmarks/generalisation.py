"""How a "lift, move over, lower" reach generalises to new goals in each DMP mode.

A 3-D position DMP (30 bases) is fitted, in each generalisation mode, to four synthetic
reaching demonstrations (``lfdassist.demo.synthetic_reach``: minimum-jerk along the
straight line plus an 8 cm vertical lift ``0.08 sin(pi s)``; starts and objects jittered
by +-5 cm as in ``learn_demo_skill``). Orientation is left out: it does not change the
position path. Each model is rolled out open loop, from rest, for the demonstrated
duration, from the demonstrations' mean start towards new grasp goals.

Demonstrations (scenarios):

A. the built-in reach to the bottle, straight in plan view;
B. the same reach bowed 4 cm to the left of the direction of travel in plan view (human
   hand paths are curved; a straight plan-view path hides what per-axis scaling does);
C. the bowed reach with its goal straight along +y of the start (x moves 1 mm): the
   ``ijspeert`` amplitude ratio ``(g - y0) / (g_ref - y0_ref)`` is singular in x.

Goals:

``ring``
    every 30 degrees of azimuth around the start, 0.2 to 0.5 m away in plan view, at the
    demonstrated goal height (objects on the table). It contains ``g_x = y0_x`` (azimuth
    90/270) and ``g_y = y0_y`` (0/180), where ``ijspeert`` zeroes that axis's forcing, and
    goals on the other side of the start (the mirror case).
``single cases``
    the demonstrated goal; the mirror goal (both plan axes flipped); x mirrored; ``g_x =
    y0_x`` and ``g_y = y0_y`` at the demonstrated distance; the goal at the start's height
    (``g_z = y0_z``); and the goal as far above the start as the demonstrated one was
    below (``goal above``).

Measures per rollout; the reference is the reach the demonstrator would make to that goal
(the same synthetic reach, same duration, same 8 cm lift and 4 cm bow):

* ``final``: distance of the last sample from the goal, mm;
* ``lift``: height above the straight start-goal line (at the same plan-view progress) of
  largest magnitude, divided by the demonstrations' lift: 1 is the demonstrated lift,
  negative a lift turned into a dip below the line;
* ``dips``: rollouts going more than 10 mm below the lower of start and goal height (the
  table line), and the deepest such excursion, mm;
* ``side``: plan-view offset from the start-goal line of largest magnitude, mm, + to the
  left of the direction of travel (the demonstrations: 0 in A, +40 in B and C);
* ``shape``: largest distance, at equal times, from the demonstrator's reach to that
  goal, mm;
* ``speed``: peak speed divided by the demonstrations' peak speed (a blow-up shows here;
  goals up to 0.5 m away, against the demonstrated 0.42 m, need up to ~1.2).

Run: ``.venv/bin/python benchmarks/generalisation.py [--record FILE]`` (``--record``:
also write the tables as a record for the docs, ``docs/data/README.md``).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from lfdassist._records import write_record
from lfdassist.demo import GRASP_IN_OBJECT, demo_scene, synthetic_reach
from lfdassist.dmp import MODES, PositionDMP
from lfdassist.spatial import Pose

LIFT = 0.08
"""Lift of the synthetic demonstrations above the straight line, m."""

DIP_LIMIT = 0.01
"""Depth below the lower of start and goal height that counts as hitting the table, m."""

BOW = 0.04
"""Plan-view bow of the curved demonstrations (scenario B and C), m."""

N_BASIS = 30
DT = 0.01
AZIMUTHS = np.arange(0, 360, 30)
DISTANCES = (0.2, 0.3, 0.4, 0.5)


@dataclass(frozen=True)
class Demos:
    """Position-only demonstrations and their summary values."""

    demos: list[tuple[np.ndarray, np.ndarray]]
    start: np.ndarray
    goal: np.ndarray
    duration: float
    bow: float
    lift: float
    peak_speed: float


def reach(
    start: np.ndarray, goal: np.ndarray, duration: float, bow: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """The demonstrator's reach from ``start`` to the grasp position ``goal``: ``(t, y)``.

    ``synthetic_reach`` (straight in plan view, 8 cm lift), with the plan-view path bowed
    ``bow`` m to the left of the direction of travel (``bow sin(pi s)``, like the lift).
    """
    target = Pose(goal - GRASP_IN_OBJECT.position)
    rec = synthetic_reach(Pose(start), target, duration=duration, lift=LIFT, dt=DT)
    u = rec.t / duration
    progress = 10 * u**3 - 15 * u**4 + 6 * u**5
    d = goal[:2] - start[:2]
    left = np.array([-d[1], d[0], 0.0]) / np.linalg.norm(d)
    return rec.t, rec.position + bow * np.sin(np.pi * progress)[:, None] * left


def make_demos(direction: np.ndarray | None = None, bow: float = 0.0, seed: int = 0) -> Demos:
    """Four jittered reaches to the bottle, or along ``direction`` (m) from each start."""
    rng = np.random.default_rng(seed)
    start, goals = demo_scene()
    bottle_grasp = goals[0].pose.compose(GRASP_IN_OBJECT).position
    demos = []
    for _ in range(4):
        s = start.position + rng.uniform(-0.05, 0.05, 3) * [1, 1, 0]
        if direction is None:
            g = bottle_grasp + rng.uniform(-0.05, 0.05, 3) * [1, 1, 0]
        else:
            g = s + direction
        demos.append(reach(s, g, 4.0 + rng.uniform(-0.5, 0.5), bow))
    return Demos(
        demos,
        np.mean([y[0] for _, y in demos], axis=0),
        np.mean([y[-1] for _, y in demos], axis=0),
        float(np.mean([t[-1] for t, _ in demos])),
        bow,
        float(np.mean([lift_above_line(y) for _, y in demos])),
        float(np.mean([peak_speed(t, y) for t, y in demos])),
    )


def lift_above_line(y: np.ndarray) -> float:
    """Height above the straight line from a path's start to its end, m, of largest magnitude.

    Each sample is compared with the line point at the same plan-view progress (projection
    of its x-y position onto the line's x-y direction). Negative when the path bulges below
    the line more than above it (a mirrored lift).
    """
    d = y[-1] - y[0]
    plan = d[:2] / (d[:2] @ d[:2])
    s = np.clip((y[:, :2] - y[0, :2]) @ plan, 0.0, 1.0)
    height = y[:, 2] - (y[0, 2] + s * d[2])
    return float(height[np.argmax(np.abs(height))])


def lateral_offset(y: np.ndarray, start: np.ndarray, goal: np.ndarray) -> float:
    """Plan-view offset from the start-goal line of largest magnitude, m; + is left."""
    d = goal[:2] - start[:2]
    left = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    offsets = (y[:, :2] - start[:2]) @ left
    return float(offsets[np.argmax(np.abs(offsets))])


def peak_speed(t: np.ndarray, y: np.ndarray) -> float:
    """Largest speed along a sampled path, m/s."""
    return float(np.max(np.linalg.norm(np.gradient(y, t, axis=0), axis=1)))


@dataclass(frozen=True)
class Result:
    """Measures of one rollout (see the module docstring)."""

    final_mm: float
    lift: float
    dip_mm: float
    side_mm: float
    shape_mm: float
    speed: float

    @property
    def dips(self) -> bool:
        """Whether the path goes more than ``DIP_LIMIT`` below start and goal."""
        return self.dip_mm > 1e3 * DIP_LIMIT


def evaluate(dmp: PositionDMP, demos: Demos, goal: np.ndarray) -> Result:
    """Roll ``dmp`` out from the demonstrations' mean start to ``goal`` and measure it."""
    start = demos.start
    _, y, v = dmp.rollout(start, goal, demos.duration, DT)
    _, ideal = reach(start, goal, demos.duration, demos.bow)
    n = min(len(y), len(ideal))
    floor = min(start[2], goal[2])
    return Result(
        final_mm=1e3 * float(np.linalg.norm(y[-1] - goal)),
        lift=lift_above_line(y) / demos.lift,
        dip_mm=1e3 * max(0.0, float(floor - np.min(y[:, 2]))),
        side_mm=1e3 * lateral_offset(y, start, goal),
        shape_mm=1e3 * float(np.max(np.linalg.norm(y[:n] - ideal[:n], axis=1))),
        speed=float(np.max(np.linalg.norm(v, axis=1))) / demos.peak_speed,
    )


def ring_goals(demos: Demos) -> list[tuple[float, float, np.ndarray]]:
    """``(azimuth deg, distance m, goal)`` around the start at the demonstrated goal height."""
    goals = []
    for az in AZIMUTHS:
        for r in DISTANCES:
            rad = np.deg2rad(az)
            goal = demos.start + r * np.array([np.cos(rad), np.sin(rad), 0.0])
            goal[2] = demos.goal[2]
            goals.append((float(az), r, goal))
    return goals


def special_goals(demos: Demos) -> list[tuple[str, np.ndarray]]:
    """Named single cases built from the demonstrated start-goal displacement."""
    s, g = demos.start, demos.goal
    d = g - s
    plan = float(np.linalg.norm(d[:2]))
    return [
        ("demo goal", g),
        ("mirror", s + d * [-1, -1, 1]),
        ("x mirrored", s + d * [-1, 1, 1]),
        ("g_x = y0_x", s + np.array([0.0, plan, d[2]])),
        ("g_y = y0_y", s + np.array([plan, 0.0, d[2]])),
        ("g_z = y0_z", s + d * [1, 1, 0]),
        ("goal above", s + d * [1, 1, -1]),
    ]


SUMMARY_HEADER = (
    f"{'mode':<11} {'final mm':>12}  {'lift / demo lift':>17}  {'dips':>12}  "
    f"{'side mm':>15}  {'shape mm':>13}  {'speed / demo':>12}\n"
    f"{'':<11} {'med':>5} {'max':>6}  {'min':>5} {'med':>5} {'max':>5}  "
    f"{'n':>5} {'max mm':>6}  {'min':>7} {'max':>7}  {'med':>6} {'max':>6}  "
    f"{'med':>5} {'max':>6}"
)


def summary_row(label: str, results: list[Result]) -> str:
    """One row summarising ``results`` (median and extremes of each measure)."""
    f = np.array([r.final_mm for r in results])
    lift = np.array([r.lift for r in results])
    dips = sum(r.dips for r in results)
    dip = max(r.dip_mm for r in results)
    side = np.array([r.side_mm for r in results])
    shape = np.array([r.shape_mm for r in results])
    speed = np.array([r.speed for r in results])
    return (
        f"{label:<11} {np.median(f):5.1f} {f.max():6.1f}  "
        f"{lift.min():5.2f} {np.median(lift):5.2f} {lift.max():5.2f}  "
        f"{f'{dips}/{len(results)}':>5} {dip:6.1f}  "
        f"{side.min():7.1f} {side.max():7.1f}  "
        f"{np.median(shape):6.1f} {shape.max():6.1f}  "
        f"{np.median(speed):5.2f} {speed.max():6.2f}"
    )


CASE_HEADER = (
    f"{'case':<11} {'mode':<11} {'final mm':>8} {'lift':>6} {'dip mm':>7} {'side mm':>8} "
    f"{'shape mm':>9} {'speed':>7}"
)


def case_row(case: str, mode: str, r: Result) -> str:
    """One row of the single-case table."""
    return (
        f"{case:<11} {mode:<11} {r.final_mm:8.1f} {r.lift:6.2f} {r.dip_mm:7.1f} "
        f"{r.side_mm:8.1f} {r.shape_mm:9.1f} {r.speed:7.2f}"
    )


RING_HEADER = (
    "demos",
    "mode",
    "final mm max",
    "lift min / med / max",
    "dips",
    "side mm min / max",
    "shape mm med / max",
    "speed med / max",
)
CASES_HEADER = (
    "case",
    "demos",
    "mode",
    "final mm",
    "lift",
    "dip mm",
    "side mm",
    "shape mm",
    "speed",
)
TABLES: dict[str, list[list[str]]] = {"ring": [], "lift": [], "cases": []}
"""The rows of the record's tables (``--record``), filled by :func:`run_scenario`."""


def signed(mm: float) -> str:
    """``+41``, ``-49`` or ``0`` (a millimetre figure with its sign, none for zero)."""
    text = f"{mm:+.0f}"
    return "0" if text in ("+0", "-0") else text


def ring_cells(label: str, mode: str, results: list[Result]) -> list[str]:
    """One row of the record's ring table (extremes over the ring's goals)."""
    lift = np.array([r.lift for r in results])
    side = np.array([r.side_mm for r in results])
    shape = np.array([r.shape_mm for r in results])
    speed = np.array([r.speed for r in results])
    return [
        label,
        mode,
        f"{max(r.final_mm for r in results):.1f}",
        f"{lift.min():.2f} / {np.median(lift):.2f} / {lift.max():.2f}",
        f"{sum(r.dips for r in results)}/{len(results)}",
        f"{signed(side.min())} / {signed(side.max())}",
        f"{np.median(shape):.0f} / {shape.max():.0f}",
        f"{np.median(speed):.2f} / {speed.max():.2f}",
    ]


def run_scenario(title: str, demos: Demos, with_cases: bool, label: str = "") -> None:
    """Fit every mode to ``demos`` and print the ring summary (and the single cases)."""
    d = demos.goal - demos.start
    az = float(np.rad2deg(np.arctan2(d[1], d[0])))
    print(f"\n== {title}")
    print(
        f"demonstrated: start {np.round(demos.start, 3)}, goal {np.round(demos.goal, 3)}, "
        f"azimuth {az:.0f} deg, {np.linalg.norm(d[:2]):.3f} m in plan, dz {d[2]:+.3f} m;\n"
        f"T {demos.duration:.2f} s, lift {1e3 * demos.lift:.0f} mm, "
        f"side offset {1e3 * demos.bow:+.0f} mm, peak speed {demos.peak_speed:.3f} m/s"
    )
    models = {m: PositionDMP.fit(demos.demos, n_basis=N_BASIS, mode=m) for m in MODES}
    goals = ring_goals(demos)
    results = {m: [evaluate(dmp, demos, g) for _, _, g in goals] for m, dmp in models.items()}
    far = [abs((a - az + 180.0) % 360.0 - 180.0) > 90.0 for a, _, _ in goals]
    print(
        f"\nring: {len(goals)} goals, azimuth every 30 deg, {DISTANCES} m from the start, "
        "at the demonstrated goal height"
    )
    print(SUMMARY_HEADER)
    for mode, res in results.items():
        print(summary_row(mode, res))
        TABLES["ring"].append(ring_cells(label, mode, res))
    print(f"\nring, the {sum(far)} goals more than 90 deg from the demonstrated azimuth:")
    print(SUMMARY_HEADER)
    for mode, res in results.items():
        print(summary_row(mode, [r for r, f in zip(res, far, strict=True) if f]))
    print("\nlift / demo lift by goal distance (median over azimuths):")
    print(f"{'mode':<11} " + " ".join(f"{f'{r:.1f} m':>7}" for r in DISTANCES))
    for mode, res in results.items():
        by_r = [
            np.median([x.lift for x, (_, dist, _) in zip(res, goals, strict=True) if dist == r])
            for r in DISTANCES
        ]
        print(f"{mode:<11} " + " ".join(f"{v:7.2f}" for v in by_r))
        if with_cases and not demos.bow:
            TABLES["lift"].append([mode, *(f"{v:.2f}" for v in by_r)])
    if with_cases:
        print("\nsingle cases:")
        print(CASE_HEADER)
        for case, goal in special_goals(demos):
            for mode, dmp in models.items():
                r = evaluate(dmp, demos, goal)
                print(case_row(case, mode, r))
                TABLES["cases"].append(
                    [case, label, mode, f"{r.final_mm:.1f}", f"{r.lift:.2f}", f"{r.dip_mm:.0f}"]
                    + [signed(r.side_mm)]
                    + [f"{r.shape_mm:.0f}", f"{r.speed:.2f}"]
                )


def main(record: Path | None = None) -> None:
    begin = time.perf_counter()
    run_scenario(
        "A. straight reach to the bottle (built-in demonstrations)", make_demos(), True, "A"
    )
    run_scenario(
        f"B. the same reach bowed {1e3 * BOW:.0f} mm to the left in plan view",
        make_demos(bow=BOW),
        True,
        "B",
    )
    run_scenario(
        "C. bowed reach straight along +y (x moves 1 mm): singular for ijspeert in x",
        make_demos(np.array([0.001, 0.40, -0.19]), bow=BOW),
        False,
        "C",
    )
    wall = time.perf_counter() - begin
    print(f"\nwall time {wall:.1f} s")
    if record is not None:
        distances = [f"{r:.1f} m" for r in DISTANCES]
        write_record(
            record,
            "generalisation of a reach to new goals, per DMP mode",
            figures={"wall": f"{wall:.1f} s"},
            tables={
                "ring": (RING_HEADER, TABLES["ring"]),
                "lift": (("mode", *distances), TABLES["lift"]),
                "cases": (CASES_HEADER, TABLES["cases"]),
            },
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--record", type=Path, help="also write the tables as a record (JSON)")
    args = parser.parse_args()
    with threadpool_limits(limits=1):  # one BLAS thread: the cores are not oversubscribed
        main(args.record)
