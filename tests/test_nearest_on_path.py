"""``predict.kernels.nearest_on_path`` against the search it stands for: every segment scored.

The reference scores every segment of the path with NumPy (the point of the segment
nearest to the position, its squared distance, plus the squared ``rho``-weighted angle
to the orientation of the segment's nearer end) and takes the least. The kernel scores
3-D segments written out, other dimensions in a loop, and takes the ``acos`` of a
segment's angle only where its bracket does not rank it; neither may change the answer.
"""

from __future__ import annotations

import numpy as np
import pytest

from lfdassist.predict.kernels import nearest_on_path

TOL = 1e-12


def _scores(
    position: np.ndarray, orientation: np.ndarray, path_p: np.ndarray, path_q: np.ndarray,
    rho: float,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Every segment's fraction ``w`` and score of one path: shapes (K - 1,), (K - 1,)."""
    a, b = path_p[:-1], path_p[1:]
    seg = b - a
    length2 = np.sum(seg * seg, axis=1)
    along = np.sum((position - a) * seg, axis=1)
    safe = np.where(length2 > 0.0, length2, 1.0)
    w = np.where(length2 > 0.0, np.clip(along / safe, 0.0, 1.0), 0.0)
    nearest = a + w[:, None] * seg
    score = np.sum((position - nearest) ** 2, axis=1)
    if rho > 0.0 and orientation.size == 4:
        k = np.arange(len(w))
        q = path_q[np.where(w < 0.5, k, k + 1)]
        dot = np.abs(q @ orientation)
        score = score + (rho * 2.0 * np.arccos(np.minimum(dot, 1.0))) ** 2
    return w, score


def _unit(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    q = rng.normal(size=(*shape, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _case(rng: np.random.Generator, samples: int, d: int) -> tuple[np.ndarray, ...]:
    """A random path of 2 goals (a random walk or a smooth arc), turning orientations."""
    if rng.random() < 0.5:
        path_p = np.cumsum(rng.normal(size=(2, samples, d)) * 0.02, axis=1)
    else:
        t = np.linspace(0.0, 1.0, samples)[None, :, None]
        bow = 0.05 * np.sin(np.pi * t) * rng.normal(size=(2, 1, d))
        path_p = 0.3 * t * rng.normal(size=(2, 1, d)) + bow
    path_q = np.cumsum(rng.normal(size=(2, samples, 4)) * 0.1, axis=1) + [0.0, 0.0, 0.0, 1.0]
    path_q /= np.linalg.norm(path_q, axis=2, keepdims=True)
    return path_p, path_q


@pytest.mark.parametrize("d", [2, 3, 6])
@pytest.mark.parametrize("rho", [0.0, 0.1, 1.0])
def test_the_nearest_segment_is_the_least_score_of_all(d: int, rho: float) -> None:
    rng = np.random.default_rng(d + int(10 * rho))
    for _ in range(200):
        samples = int(rng.integers(2, 52))
        path_p, path_q = _case(rng, samples, d)
        position = path_p[0, rng.integers(samples)] + rng.normal(size=d) * 0.03
        orientation = _unit(rng, ())
        for oriented in (True, False):
            o = orientation if oriented else np.zeros(0)
            q = path_q if oriented else path_q[:, :, :0]
            k, w = nearest_on_path(position, o, path_p, q, 0, rho)
            w_all, score = _scores(position, o, path_p[0], q[0], rho)
            assert 0 <= k < samples - 1
            assert score[k] <= score.min() + TOL
            assert w == pytest.approx(w_all[k], abs=TOL)


def test_the_angle_decides_between_segments_equally_near() -> None:
    # Two parallel segments 1 cm either side of the position, the same distance from it;
    # the orientation near that of the nearer end of one of them: that one.
    rng = np.random.default_rng(3)
    path_p = np.array([[[0.0, -0.01, 0.0], [0.1, -0.01, 0.0], [0.1, 0.01, 0.0],
                        [0.0, 0.01, 0.0]]])  # fmt: skip
    for _ in range(100):
        path_q = _unit(rng, (1, 4))
        x = rng.uniform(0.02, 0.08)
        position = np.array([x, 0.0, 0.0])
        segment = int(rng.choice([0, 2]))
        end = (0 if x < 0.05 else 1) if segment == 0 else (2 if x > 0.05 else 3)
        turned = path_q[0, end] + rng.normal(size=4) * 1e-3
        orientation = turned / np.linalg.norm(turned)
        k, _ = nearest_on_path(position, orientation, path_p, path_q, 0, 0.1)
        _, score = _scores(position, orientation, path_p[0], path_q[0], 0.1)
        assert score[k] <= score.min() + TOL
        assert k == segment


def test_of_equal_segments_the_first() -> None:
    # Out and back along the same points: each segment has a twin of the same score.
    line = np.linspace([0.0, 0.0, 0.0], [0.3, 0.1, 0.0], 11)
    path_p = np.concatenate([line, line[-2::-1]])[None]
    path_q = np.tile([0.0, 0.0, 0.0, 1.0], (1, path_p.shape[1], 1))
    for x in np.linspace(0.0, 0.3, 7):
        position = np.array([x, x / 3.0, 0.02])
        k, _ = nearest_on_path(position, path_q[0, 0], path_p, path_q, 0, 0.1)
        _, score = _scores(position, path_q[0, 0], path_p[0], path_q[0], 0.1)
        assert k == int(np.flatnonzero(score <= score.min() + TOL)[0])
        assert k < 10


def test_the_written_out_3d_search_is_the_general_one() -> None:
    # A planar path in 2-D (the loop) and with z = 0 in 3-D (written out): the same
    # segment and the same fraction, to the bit.
    rng = np.random.default_rng(5)
    for _ in range(200):
        path_p, path_q = _case(rng, int(rng.integers(2, 52)), 2)
        position = rng.normal(size=2) * 0.1
        orientation = _unit(rng, ())
        flat = np.concatenate([path_p, np.zeros((*path_p.shape[:2], 1))], axis=2)
        for rho in (0.0, 0.1):
            two = nearest_on_path(position, orientation, path_p, path_q, 1, rho)
            three = nearest_on_path(np.append(position, 0.0), orientation, flat, path_q, 1, rho)
            assert two == three
