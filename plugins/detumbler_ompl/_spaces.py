"""OMPL state spaces seen as rows of floats plus a metric (:class:`SpaceLayout`).

The planner core never sees OMPL states: it plans on rows of floats. A
:class:`SpaceLayout` says how a state of a supported OMPL space maps to a row
and back, and gives the core's :class:`~detumbler.planning.metric.SpaceMetric`
(OMPL's distance, measure and interpolation on that space):

=============================  =========================================
OMPL space                     columns of a row
=============================  =========================================
``RealVectorStateSpace(n)``    ``n`` coordinates
``SO2StateSpace``              the angle [rad], in ``[-pi, pi]``
``SO3StateSpace``              the unit quaternion ``x, y, z, w``
``SE2StateSpace``              ``x, y, yaw``
``SE3StateSpace``              ``x, y, z`` and the quaternion ``x, y, z, w``
``CompoundStateSpace``         its subspaces' columns in order (nested ones too)
=============================  =========================================

A compound space's distance is OMPL's: the sum of its subspaces' distances
times their weights (``getSubspaceWeight``; SE2's angle has weight 0.5).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from detumbler.errors import UnsupportedSpaceError
from detumbler.planning.metric import MetricPart, SpaceMetric

SUPPORTED = (
    "ob.RealVectorStateSpace, ob.SO2StateSpace, ob.SO3StateSpace, ob.SE2StateSpace,"
    " ob.SE3StateSpace, and ob.CompoundStateSpace built from these"
)
# OMPL's StateSpaceType values (not bound as names in OMPL 2.0.1's Python module)
_UNKNOWN, _REAL, _SO2, _SO3, _SE2, _SE3, _DUBINS, _REEDS_SHEPP = 0, 1, 2, 3, 4, 5, 8, 9
_WHY_NOT = {
    _DUBINS: (
        "its distance is not symmetric (a -> b and b -> a differ) and its motions are"
        " curves, while Bi-FMT*'s two trees share one symmetric edge cost"
    ),
    _REEDS_SHEPP: (
        "its motions are Reeds-Shepp curves whose distance has no vectorised form here;"
        " the exact neighbour search needs one"
    ),
}

Reader = Callable[[Any], list[float]]
Writer = Callable[[Any, list[float]], None]


def _bounds(space: Any) -> tuple[tuple[float, ...], tuple[float, ...]]:
    b = space.getBounds()
    return tuple(float(x) for x in b.low), tuple(float(x) for x in b.high)


def _real(n: int) -> tuple[Reader, Writer]:
    def read(s: Any) -> list[float]:
        return [s[i] for i in range(n)]

    def write(s: Any, x: list[float]) -> None:
        for i in range(n):
            s[i] = x[i]

    return read, write


def _so2_read(s: Any) -> list[float]:
    return [s.value]


def _so2_write(s: Any, x: list[float]) -> None:
    s.value = x[0]


def _so3_read(s: Any) -> list[float]:
    return [s.x, s.y, s.z, s.w]


def _so3_write(s: Any, x: list[float]) -> None:
    s.x, s.y, s.z, s.w = x


def _se2_read(s: Any) -> list[float]:
    return [s.getX(), s.getY(), s.getYaw()]


def _se2_write(s: Any, x: list[float]) -> None:
    s.setXY(x[0], x[1])
    s.setYaw(x[2])


def _se3_read(s: Any) -> list[float]:
    r = s.rotation()
    return [s.getX(), s.getY(), s.getZ(), r.x, r.y, r.z, r.w]


def _se3_write(s: Any, x: list[float]) -> None:
    s.setXYZ(x[0], x[1], x[2])
    r = s.rotation()
    r.x, r.y, r.z, r.w = x[3:7]


def _parse(
    space: Any,
    weight: float,
    path: tuple[int, ...],
    out: list[tuple[Any, ...]],
    spaces: list[Any] | None = None,
) -> list[MetricPart]:
    """Append ``(path, width, read, write)`` leaves to ``out``; return their metric parts.

    ``spaces`` gets the OMPL space of each part (SE2's and SE3's two subspaces).
    """
    spaces = [] if spaces is None else spaces
    kind = int(space.getType())
    name = type(space).__name__
    if kind == _REAL and not space.isCompound():
        lo, hi = _bounds(space)
        out.append((path, len(lo), *_real(len(lo))))
        spaces.append(space)
        return [MetricPart("real", weight, lo, hi)]
    if kind == _SO2:
        out.append((path, 1, _so2_read, _so2_write))
        spaces.append(space)
        return [MetricPart("so2", weight)]
    if kind == _SO3:
        out.append((path, 4, _so3_read, _so3_write))
        spaces.append(space)
        return [MetricPart("so3", weight)]
    if kind in (_SE2, _SE3) and space.isCompound():
        lo, hi = _bounds(space)
        w_pos, w_rot = (float(space.getSubspaceWeight(i)) for i in range(2))
        rot = MetricPart("so2" if kind == _SE2 else "so3", weight * w_rot)
        if kind == _SE2:
            out.append((path, 3, _se2_read, _se2_write))
        else:
            out.append((path, 7, _se3_read, _se3_write))
        spaces += [space.getSubspace(0), space.getSubspace(1)]
        return [MetricPart("real", weight * w_pos, lo, hi), rot]
    if kind == _UNKNOWN and space.isCompound():
        parts: list[MetricPart] = []
        for i in range(int(space.getSubspaceCount())):
            w = weight * float(space.getSubspaceWeight(i))
            parts += _parse(space.getSubspace(i), w, (*path, i), out, spaces)
        return parts
    why = _WHY_NOT.get(kind, "it is not one of the supported spaces")
    raise UnsupportedSpaceError(f"{name} is not supported: {why}; supported: {SUPPORTED}")


class SpaceLayout:
    """How states of an OMPL space map to rows of floats, and the space's metric.

    Args:
        space: a supported OMPL state space (:data:`SUPPORTED`), with bounds
            set on its real-vector parts.

    Attributes:
        columns: width of a row.
        metric: the :class:`~detumbler.planning.metric.SpaceMetric`; ``None``
            for a plain ``RealVectorStateSpace`` (the core's Euclidean fast
            path).
        parts: the metric's parts (also for a real vector space).
        lower, upper: ``(columns,)`` bounding box of the rows.
        euclidean: True for a plain ``RealVectorStateSpace``.

    Raises:
        UnsupportedSpaceError: any other space (Dubins, Reeds-Shepp, discrete,
            time, constrained, ...); the message names the supported ones.
    """

    def __init__(self, space: Any) -> None:
        leaves: list[tuple[Any, ...]] = []
        self._part_spaces: list[Any] = []
        parts = _parse(space, 1.0, (), leaves, self._part_spaces)
        self._leaves = leaves
        full = SpaceMetric(tuple(parts), float(space.getMeasure()) or None)
        self.parts = full.parts
        self.columns = full.columns
        self.lower, self.upper = full.lower, full.upper
        self.euclidean = int(space.getType()) == _REAL and not space.isCompound()
        self.metric: SpaceMetric | None = None if self.euclidean else full

    def describes(self, space: Any) -> bool:
        """Whether this layout is still that of ``space``, checked cheaply.

        True only for a plain ``RealVectorStateSpace`` of this layout's
        width and bounds (all a real vector space's layout depends on);
        False for every other space, whose layout is then built again.
        """
        if not self.euclidean or int(space.getType()) != _REAL or space.isCompound():
            return False
        lo, hi = _bounds(space)
        return lo == tuple(self.lower.tolist()) and hi == tuple(self.upper.tolist())

    def segment_counts(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.int64]:
        """OMPL's ``validSegmentCount`` of each motion ``A[i] -> B[i]`` (not a real vector space).

        A compound space's count is the largest of its subspaces' counts,
        each ``factor * ceil(d / L)`` with the subspace's own (unweighted)
        distance ``d``, longest valid segment ``L`` and count factor, read
        from OMPL now (after ``si.setup()``).

        Returns:
            ``(m,)`` int array, each at least 1.
        """
        assert self.metric is not None
        d = self.metric.part_distances(A, B)
        L = np.array([float(s.getLongestValidSegmentLength()) for s in self._part_spaces])
        f = np.array([int(s.getValidSegmentCountFactor()) for s in self._part_spaces])
        counts = (f * np.ceil(d / L)).astype(np.int64).max(axis=1)
        return np.maximum(counts, 1)

    def to_list(self, state: Any) -> list[float]:
        """The state as a list of ``columns`` floats (cheaper than an array for one state)."""
        row: list[float] = []
        for path, _, read, _ in self._leaves:
            sub = state
            for i in path:
                sub = sub[i]
            row += read(sub)
        return row

    def to_array(self, state: Any) -> NDArray[np.float64]:
        """The state as a ``(columns,)`` row."""
        return np.array(self.to_list(state), dtype=float)

    def fill(self, state: Any, x: NDArray[np.float64]) -> Any:
        """Write the row ``x`` into an allocated state of the space; returns the state."""
        return self.fill_list(state, np.asarray(x, dtype=float).tolist())

    def fill_list(self, state: Any, values: list[float]) -> Any:
        """Write ``columns`` Python floats into an allocated state; returns the state.

        Cheaper than :meth:`fill` per state: convert a whole ``(n, columns)``
        array once with ``.tolist()`` and fill from its rows (no numpy scalar
        per element; element assignment is the fastest write OMPL 2.0.1's
        bindings offer, faster than a slice assignment).
        """
        if self.euclidean:
            for i, v in enumerate(values):
                state[i] = v
            return state
        c = 0
        for path, width, _, write in self._leaves:
            sub = state
            for i in path:
                sub = sub[i]
            write(sub, values[c : c + width])
            c += width
        return state

    def path_to_array(self, path: Any) -> NDArray[np.float64]:
        """The waypoints of an ``og.PathGeometric`` as a ``(k, columns)`` array."""
        rows = [self.to_array(path.getState(j)) for j in range(path.getStateCount())]
        return np.array(rows, dtype=float).reshape(len(rows), self.columns)


def layout_of(si: Any) -> SpaceLayout:
    """The :class:`SpaceLayout` of a ``SpaceInformation``'s state space."""
    return SpaceLayout(si.getStateSpace())


def check_space(si: Any) -> None:
    """Raise :class:`~detumbler.errors.UnsupportedSpaceError` unless ``si``'s space is supported."""
    _parse(si.getStateSpace(), 1.0, (), [])
