"""Metrics of non-Euclidean configuration spaces, for planning on OMPL-style state spaces.

A state is a row of floats made of consecutive parts, each one of:

- ``"real"``: ``w`` coordinates in a box, Euclidean distance;
- ``"so2"``: one angle in ``[-pi, pi]`` [rad], distance ``min(|a - b|, 2 pi - |a - b|)``;
- ``"so3"``: a unit quaternion ``(x, y, z, w)``, distance ``acos(|<q1, q2>|)`` [rad].

The distance between two states is the weighted sum of the parts' distances,
as OMPL's ``CompoundStateSpace::distance`` (SE2 is a 2-D real part plus an SO2
part of weight 0.5, SE3 a 3-D real part plus an SO3 part). :class:`SpaceMetric`
gives the distances, exact k-nearest and ball neighbours under that metric
(brute force in chunks of distance rows), interpolation along the space's
geodesics (OMPL's ``interpolate`` formulas), uniform samples from points of the
unit cube, and the space's measure (OMPL's ``getMeasure``). The planner core
uses it instead of its Euclidean grid when a problem carries one as
``problem.metric``; nothing here imports OMPL.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from detumbler.errors import InvalidInputError, PlanningInterrupted
from detumbler.planning._metric_knn import QUAT_EPS as _QUAT_EPS
from detumbler.planning._metric_knn import candidate_distances, knn_rows
from detumbler.planning.objectives import AdditiveObjective, _segments

KINDS = ("real", "so2", "so3")
# Distance entries per chunk of the brute-force neighbour search.
_CHUNK_ENTRIES = 1 << 22
# Fewest rows for which the k-d tree search on an embedding is tried.
_EMBED_MIN_ROWS = 2000


@dataclass(frozen=True)
class MetricPart:
    """One part of a state: a kind, a weight and (for ``"real"``) its box.

    Attributes:
        kind: ``"real"``, ``"so2"`` or ``"so3"``.
        weight: factor of this part's distance in the sum, > 0.
        lower: ``"real"``: the box's lower bounds, one per coordinate; else empty.
        upper: ``"real"``: the box's upper bounds; else empty.
    """

    kind: str
    weight: float = 1.0
    lower: tuple[float, ...] = ()
    upper: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InvalidInputError(f"part kind must be one of {KINDS}, got {self.kind!r}")
        if not (math.isfinite(self.weight) and self.weight > 0.0):
            raise InvalidInputError(f"part weight must be finite and > 0, got {self.weight!r}")
        if self.kind == "real":
            lo, hi = np.asarray(self.lower, float), np.asarray(self.upper, float)
            if lo.shape != hi.shape or lo.size == 0 or not np.all(hi > lo):
                raise InvalidInputError(
                    "a real part needs lower and upper bounds of one length >= 1 with upper >"
                    f" lower, got lower={self.lower}, upper={self.upper}"
                )
        elif self.lower or self.upper:
            raise InvalidInputError(f"a {self.kind} part takes no bounds")

    @property
    def width(self) -> int:
        """Columns of the part in a state row."""
        return len(self.lower) if self.kind == "real" else (1 if self.kind == "so2" else 4)

    @property
    def dimension(self) -> int:
        """Dimension of the part's manifold (3 for SO3's quaternion)."""
        return len(self.lower) if self.kind == "real" else (1 if self.kind == "so2" else 3)

    @property
    def measure(self) -> float:
        """OMPL's ``getMeasure``: box volume, 2 pi for SO2, pi^2 for SO3."""
        if self.kind == "real":
            return float(np.prod(np.subtract(self.upper, self.lower)))
        return 2.0 * math.pi if self.kind == "so2" else math.pi**2


@dataclass(frozen=True)
class SpaceMetric:
    """A compound state space's metric, geodesics and uniform sampling.

    Args:
        parts: the parts in column order.
        measure: the space's measure; ``None``: the product of the parts'
            weights times their measures (OMPL's ``getMeasure`` of one flat
            compound space; nested compound spaces weigh differently, so
            pass OMPL's own value for them).

    Attributes:
        parts: as above.
        columns: width of a state row (sum of the parts' widths).
        dimension: the space's dimension (OMPL's ``getDimension``), for the
            neighbour count and the eq. (20) radius.
        measure: as above, a float.
        lower, upper: ``(columns,)`` bounding box of state rows (a real part's
            bounds, ``[-pi, pi]`` for an angle, ``[-1, 1]`` for a quaternion).
    """

    parts: tuple[MetricPart, ...]
    measure: float | None = None
    columns: int = field(init=False)
    dimension: int = field(init=False)
    lower: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    upper: NDArray[np.float64] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        parts = tuple(self.parts)
        if not parts or not all(isinstance(p, MetricPart) for p in parts):
            raise InvalidInputError("a SpaceMetric needs one or more MetricPart parts")
        object.__setattr__(self, "parts", parts)
        object.__setattr__(self, "columns", sum(p.width for p in parts))
        object.__setattr__(self, "dimension", sum(p.dimension for p in parts))
        if self.measure is None:
            # as OMPL's CompoundStateSpace::getMeasure of one flat compound space
            measure = float(np.prod([p.weight * p.measure for p in parts]))
        else:
            measure = float(self.measure)
            if not (math.isfinite(measure) and measure > 0.0):
                raise InvalidInputError(f"measure must be finite and > 0, got {self.measure!r}")
        object.__setattr__(self, "measure", measure)
        lo: list[float] = []
        hi: list[float] = []
        for p in parts:
            if p.kind == "real":
                lo += list(p.lower)
                hi += list(p.upper)
            elif p.kind == "so2":
                lo, hi = lo + [-math.pi], hi + [math.pi]
            else:
                lo, hi = lo + [-1.0] * 4, hi + [1.0] * 4
        object.__setattr__(self, "lower", np.array(lo))
        object.__setattr__(self, "upper", np.array(hi))

    @classmethod
    def euclidean(cls, lower: Sequence[float], upper: Sequence[float]) -> SpaceMetric:
        """One real part over the box ``[lower, upper]``."""
        return cls((MetricPart("real", 1.0, tuple(lower), tuple(upper)),))

    def _slices(self) -> list[tuple[MetricPart, slice]]:
        out, c = [], 0
        for p in self.parts:
            out.append((p, slice(c, c + p.width)))
            c += p.width
        return out

    def distances(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distances of the row pairs ``A[i], B[i]``, an ``(m,)`` array (OMPL's ``distance``)."""
        A, B = _segments(A, B)
        self._check_width(A)
        out = np.zeros(A.shape[0])
        for p, s in self._slices():
            a, b = A[:, s], B[:, s]
            if p.kind == "real":
                d = np.linalg.norm(a - b, axis=1)
            elif p.kind == "so2":
                d = np.abs(a[:, 0] - b[:, 0])
                d = np.where(d > math.pi, 2.0 * math.pi - d, d)
            else:
                d = _arc(np.abs(np.einsum("ij,ij->i", a, b)))
            out += p.weight * d
        return out

    def part_distances(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """Unweighted distances of each part for the row pairs ``A[i], B[i]``, ``(m, parts)``."""
        A, B = _segments(A, B)
        self._check_width(A)
        out = np.empty((A.shape[0], len(self.parts)))
        for j, (p, s) in enumerate(self._slices()):
            out[:, j] = SpaceMetric((p,)).distances(A[:, s], B[:, s]) / p.weight
        return out

    def to_rows(self, X: NDArray[np.float64], Y: NDArray[np.float64]) -> NDArray[np.float64]:
        """All distances between the rows of ``X`` and of ``Y``, an ``(n, m)`` array."""
        out = np.zeros((X.shape[0], Y.shape[0]))
        for p, s in self._slices():
            a, b = X[:, s], Y[:, s]
            if p.kind == "real":
                sq = np.zeros_like(out)
                for c in range(a.shape[1]):
                    t = a[:, c, None] - b[None, :, c]
                    sq += t * t
                d = np.sqrt(sq, out=sq)
            elif p.kind == "so2":
                d = np.abs(a[:, 0, None] - b[None, :, 0])
                d = np.where(d > math.pi, 2.0 * math.pi - d, d)
            else:
                d = _arc(np.abs(a @ b.T))
            out += p.weight * d
        return out

    def knn(
        self,
        X: NDArray[np.float64],
        k: int,
        should_stop: Callable[[], bool] | None = None,
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """The ``k`` nearest other rows of every row (exact, compiled brute force).

        Args:
            X: ``(n, columns)`` rows.
            k: neighbours per row, ``1 <= k <= n - 1``.
            should_stop: polled between chunks of rows (about
                ``2^22 / n`` rows each).

        Returns:
            ``(indices, dist)``, both ``(n * k,)``: row ``p``'s neighbours and
            their distances at ``[p*k:(p+1)*k]``, in no particular order.

        Raises:
            PlanningInterrupted: ``should_stop`` returned True.
        """
        X = np.ascontiguousarray(X, dtype=float)
        n = X.shape[0]
        if not 1 <= k <= n - 1:
            raise InvalidInputError(f"k must be in [1, n - 1] = [1, {n - 1}], got {k}")
        self._check_width(X)
        if n >= _EMBED_MIN_ROWS and 4 * k < n and self._embeds_well():
            return self._knn_embedded(X, k)
        kinds, starts, weights = self._codes()
        indices = np.empty(n * k, dtype=np.int64)
        dist = np.empty(n * k)
        step = max(1, _CHUNK_ENTRIES // n)
        for lo in range(0, n, step):
            if lo > 0 and should_stop is not None and should_stop():
                raise PlanningInterrupted("stopped while finding nearest neighbours")
            knn_rows(X, kinds, starts, weights, k, lo, min(lo + step, n), indices, dist)
        return indices, dist

    def _embeds_well(self) -> bool:
        """Whether :meth:`embed`'s lower bound is tight enough to prune (one part, or SE2-like)."""
        kinds = [p.kind for p in self.parts]
        return len(kinds) == 1 or (len(kinds) == 2 and "so3" not in kinds)

    def embed(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """Rows mapped to a Euclidean space where distances bound the metric from below.

        Each part, times its weight: real coordinates as they are, an angle
        as ``(cos, sin)`` (chord <= arc), a quaternion as its rotation matrix
        over ``2 sqrt 2`` (``sin d <= d``, whatever the quaternion's sign).
        So ``|E(a) - E(b)| = sqrt(sum (w_i c_i)^2) <= sum w_i d_i = d(a, b)``.

        Returns:
            ``(n, e)`` array.
        """
        cols: list[NDArray[np.float64]] = []
        for p, s in self._slices():
            q = X[:, s]
            if p.kind == "real":
                cols.append(p.weight * q)
            elif p.kind == "so2":
                cols.append(p.weight * np.column_stack([np.cos(q[:, 0]), np.sin(q[:, 0])]))
            else:
                x, y, z, w = q.T
                R = np.column_stack(
                    [
                        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
                    ]
                )  # fmt: skip
                cols.append(p.weight / (2.0 * math.sqrt(2.0)) * R)
        return np.hstack(cols)

    def _knn_embedded(
        self, X: NDArray[np.float64], k: int
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Exact k nearest from a k-d tree on :meth:`embed`, verified row by row.

        Candidates are each row's ``3k`` nearest in the embedding; the ``k``
        nearest of them under the metric are the answer when the ``k``-th
        distance is at most the last candidate's embedded distance (every
        other row is then at least that far under the metric too); rows
        where it is not are searched by brute force.
        """
        n = X.shape[0]
        E = self.embed(X)
        kc = min(n - 1, 3 * k) + 1  # with the row itself
        from scipy.spatial import cKDTree  # only non-Euclidean spaces need it

        ed, ei = cKDTree(E).query(E, kc)
        kinds, starts, weights = self._codes()
        exact = np.empty((n, kc))
        candidate_distances(X, kinds, starts, weights, np.ascontiguousarray(ei), exact)
        part = np.argpartition(exact, k - 1, axis=1)[:, :k]
        dist = np.take_along_axis(exact, part, axis=1)
        indices = np.take_along_axis(ei, part, axis=1).astype(np.int64)
        indices, dist = np.ascontiguousarray(indices.ravel()), np.ascontiguousarray(dist.ravel())
        unsure = np.flatnonzero(dist.reshape(n, k).max(axis=1) > ed[:, -1])
        for p in unsure:
            knn_rows(X, kinds, starts, weights, k, p, p + 1, indices, dist)
        return indices, dist

    def _codes(self) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
        """Parts as arrays for the compiled kernel: kind codes, first columns (+ end), weights."""
        kinds = np.array([KINDS.index(p.kind) for p in self.parts], dtype=np.int64)
        starts = np.zeros(len(self.parts) + 1, dtype=np.int64)
        np.cumsum([p.width for p in self.parts], out=starts[1:])
        weights = np.array([p.weight for p in self.parts])
        return kinds, starts, weights

    def ball(
        self,
        X: NDArray[np.float64],
        r: float,
        should_stop: Callable[[], bool] | None = None,
    ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Neighbours within distance ``r`` of every row, itself excluded, as CSR.

        Args:
            X: ``(n, columns)`` rows.
            r: the radius.
            should_stop: polled between chunks of rows.

        Returns:
            ``(indptr, indices)``: row ``p``'s neighbours are
            ``indices[indptr[p]:indptr[p+1]]``, in increasing order.

        Raises:
            PlanningInterrupted: ``should_stop`` returned True.
        """
        n = X.shape[0]
        step = max(1, _CHUNK_ENTRIES // max(n, 1))
        cols: list[NDArray[np.int64]] = []
        counts = np.zeros(n, dtype=np.int64)
        for lo in range(0, n, step):
            if lo > 0 and should_stop is not None and should_stop():
                raise PlanningInterrupted("stopped while finding ball neighbours")
            D = self.to_rows(X[lo : lo + step], X)
            rows = np.arange(D.shape[0])
            D[rows, lo + rows] = np.inf
            i, j = np.nonzero(D <= r)
            cols.append(j.astype(np.int64))
            counts[lo : lo + step] = np.bincount(i, minlength=D.shape[0])
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(counts, out=indptr[1:])
        indices = np.concatenate(cols) if cols else np.zeros(0, dtype=np.int64)
        return indptr, np.ascontiguousarray(indices)

    def interpolate(
        self, A: NDArray[np.float64], B: NDArray[np.float64], t: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """States at fractions ``t[i]`` along the geodesics ``A[i] -> B[i]``, ``(m, columns)``.

        OMPL's ``interpolate`` per part: linear for real parts, the shorter
        arc (wrapped into ``[-pi, pi]``) for SO2, slerp along the shorter arc
        for SO3 (the start quaternion when the two are closer than 1e-9).
        """
        A, B = _segments(A, B)
        t = np.broadcast_to(np.asarray(t, dtype=float), (A.shape[0],))
        out = np.empty_like(A)
        for p, s in self._slices():
            a, b = A[:, s], B[:, s]
            if p.kind == "real":
                out[:, s] = a + t[:, None] * (b - a)
            elif p.kind == "so2":
                out[:, s] = _so2_interpolate(a[:, 0], b[:, 0], t)[:, None]
            else:
                out[:, s] = _so3_interpolate(a, b, t)
        return out

    def from_unit(self, U: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map unit-cube points ``(n, dimension)`` to uniformly spread states ``(n, columns)``.

        Real parts scale to their box, angles to ``[-pi, pi)``, and three
        coordinates become a uniform quaternion (Shoemake's map, as OMPL's
        ``SO3StateSampler::sampleUniform``).
        """
        U = np.asarray(U, dtype=float)
        if U.ndim != 2 or U.shape[1] != self.dimension:
            raise InvalidInputError(
                f"U must be an (n, {self.dimension}) array of unit-cube points, got {U.shape}"
            )
        out = np.empty((U.shape[0], self.columns))
        c = u = 0
        for p in self.parts:
            cols = U[:, u : u + p.dimension]
            if p.kind == "real":
                lo, hi = np.asarray(p.lower), np.asarray(p.upper)
                out[:, c : c + p.width] = lo + cols * (hi - lo)
            elif p.kind == "so2":
                out[:, c] = -math.pi + 2.0 * math.pi * cols[:, 0]
            else:
                out[:, c : c + 4] = _shoemake(cols)
            c += p.width
            u += p.dimension
        return out

    def inside(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each row is a state: in the box, angles in [-pi, pi], unit quaternions."""
        ok = np.ones(Q.shape[0], dtype=bool)
        for p, s in self._slices():
            q = Q[:, s]
            if p.kind == "so3":
                ok &= np.abs(np.einsum("ij,ij->i", q, q) - 1.0) < 1e-6
            else:
                ok &= np.all((q >= self.lower[s]) & (q <= self.upper[s]), axis=1)
        return ok

    def _check_width(self, A: NDArray[np.float64]) -> None:
        if A.shape[1] != self.columns:
            raise InvalidInputError(f"states must have {self.columns} columns, got {A.shape[1]}")


def _arc(dot: NDArray[np.float64]) -> NDArray[np.float64]:
    """OMPL's SO3 ``arcLength`` from ``|<q1, q2>|``: 0 above 1 - 1e-9, else acos."""
    return np.where(dot > 1.0 - _QUAT_EPS, 0.0, np.arccos(np.minimum(dot, 1.0)))


def _so2_interpolate(
    a: NDArray[np.float64], b: NDArray[np.float64], t: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``SO2StateSpace::interpolate``: the shorter way round, wrapped into [-pi, pi]."""
    diff = b - a
    wrap = np.abs(diff) > math.pi
    short = np.where(diff > 0.0, 2.0 * math.pi - diff, -2.0 * math.pi - diff)
    out = np.where(wrap, a - short * t, a + diff * t)
    out = np.where(wrap & (out > math.pi), out - 2.0 * math.pi, out)
    return np.where(wrap & (out < -math.pi), out + 2.0 * math.pi, out)


def _so3_interpolate(
    a: NDArray[np.float64], b: NDArray[np.float64], t: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``SO3StateSpace::interpolate``: slerp along the shorter arc."""
    dq = np.einsum("ij,ij->i", a, b)
    theta = _arc(np.abs(dq))
    moving = theta > np.finfo(float).eps
    th = np.where(moving, theta, 1.0)
    s0 = np.sin((1.0 - t) * th) / np.sin(th)
    s1 = np.sin(t * th) / np.sin(th)
    s1 = np.where(dq < 0.0, -s1, s1)
    out = a * s0[:, None] + b * s1[:, None]
    return np.where(moving[:, None], out, a)


def _shoemake(U: NDArray[np.float64]) -> NDArray[np.float64]:
    """Uniform unit quaternions ``(x, y, z, w)`` from ``(n, 3)`` unit-cube points."""
    u0, u1, u2 = U[:, 0], U[:, 1], U[:, 2]
    r1, r2 = np.sqrt(1.0 - u0), np.sqrt(u0)
    t1, t2 = 2.0 * math.pi * u1, 2.0 * math.pi * u2
    return np.stack([r1 * np.sin(t1), r1 * np.cos(t1), r2 * np.sin(t2), r2 * np.cos(t2)], axis=1)


class MetricLength(AdditiveObjective):
    """Path length under a :class:`SpaceMetric` (OMPL's path length on that space).

    Attributes:
        metric: the metric.
        cost_per_length: 1: the planners' cost-to-go estimate is the metric
            distance itself (``SpaceMetric.to_rows``).
    """

    cost_per_length: float = 1.0

    def __init__(self, metric: SpaceMetric) -> None:
        """Price segments by ``metric.distances``."""
        self.metric = metric

    def edge_costs(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """Metric lengths of the segments ``A[i] -> B[i]``, an ``(m,)`` array."""
        return self.metric.distances(A, B)

    def __repr__(self) -> str:
        return f"MetricLength({self.metric!r})"
