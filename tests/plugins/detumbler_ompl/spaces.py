"""Planning problems on OMPL's non-Euclidean state spaces, for the OMPL adapter's tests.

Each problem is a state space, obstacles, a start and a goal, with its
validity written twice: a plain Python function of one state (what OMPL users
write, for the per-state mode) and a numpy function of ``(n, d)`` rows (the
fast path, :class:`~detumbler_ompl.validity.BatchStateValidityChecker`); the
two agree on every state. Rows follow :mod:`detumbler_ompl._spaces` (SE2
``x, y, yaw``; SE3 ``x, y, z, qx, qy, qz, qw``; SO2 joints one angle each).

=============  ================================================================
``so2``        an angle; ``|angle| < 0.5`` blocked, 1 -> -1 goes round through pi
``so3``        an orientation; a ball around a 1.5 rad turn about z blocked
``se2``        a rod (0.3 long) in a 2 x 2 box with two discs in the way
``se3``        a rod (0.4 long) through a 0.3 x 0.3 window in a wall, turning
``base_arm``   an SE2 base among discs plus a 2-joint real-vector arm
``arm7``       a planar arm of 7 continuous (SO2) joints swinging past discs
=============  ================================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import ompl.base as ob
import ompl.geometric as og
from detumbler_ompl._spaces import SpaceLayout
from detumbler_ompl.validity import BatchStateValidityChecker
from numpy.typing import NDArray

from detumbler.errors import InvalidInputError

Rows = NDArray[np.float64]


@dataclass(frozen=True)
class SpaceProblem:
    """A problem on an OMPL space: the space, its validity and its queries.

    Attributes:
        name: the problem's name (:data:`PROBLEMS`).
        make_space: builds a fresh OMPL state space (bounds set).
        valid_row: validity of one row, a sequence of floats -> bool.
        valid_rows: validity of ``(n, d)`` rows -> ``(n,)`` bools.
        start: the start row.
        goals: goal rows; the first is the main goal, the others worse ones
            (farther or blocked), for ``ob.GoalStates`` problems.
        resolution: motion-check resolution as a fraction of the space's extent.
    """

    name: str
    make_space: Callable[[], Any]
    valid_row: Callable[[Sequence[float]], bool]
    valid_rows: Callable[[Rows], NDArray[np.bool_]]
    start: tuple[float, ...]
    goals: tuple[tuple[float, ...], ...]
    resolution: float = 0.005

    def setup(self, batch: bool, goal_states: bool = False) -> Any:
        """An ``og.SimpleSetup`` for this problem, set up, with no planner.

        Args:
            batch: validity through a :class:`BatchStateValidityChecker` (the
                fast path for detumbler's planners; OMPL's call its scalar
                twin) instead of a plain Python function of one state.
            goal_states: an ``ob.GoalStates`` of all :attr:`goals` instead of
                an ``ob.GoalState`` of the first.
        """
        space = self.make_space()
        ss = og.SimpleSetup(space)
        si = ss.getSpaceInformation()
        layout = SpaceLayout(space)
        if batch:
            ss.setStateValidityChecker(
                BatchStateValidityChecker(si, self.valid_rows, self.valid_row)
            )
        else:
            read, valid = layout.to_list, self.valid_row
            ss.setStateValidityChecker(lambda s: valid(read(s)))
        si.setStateValidityCheckingResolution(self.resolution)
        start = layout.fill(space.allocState(), np.array(self.start))
        if goal_states:
            goal = ob.GoalStates(si)
            for row in self.goals:
                goal.addState(layout.fill(space.allocState(), np.array(row)))
            ss.setStartState(start)
            ss.setGoal(goal)
        else:
            ss.setStartAndGoalStates(
                start, layout.fill(space.allocState(), np.array(self.goals[0]))
            )
        si.setup()
        ss._detumbler_keep = (space, start)
        return ss


def _box(n: int, lo: float, hi: float) -> Any:
    b = ob.RealVectorBounds(n)
    b.setLow(lo)
    b.setHigh(hi)
    return b


# -- so2 ---------------------------------------------------------------------


def _so2_row(x: Sequence[float]) -> bool:
    return abs(x[0]) >= 0.5


def _so2_rows(X: Rows) -> NDArray[np.bool_]:
    return np.abs(X[:, 0]) >= 0.5


# -- so3 ---------------------------------------------------------------------

_SO3_OBSTACLE = (0.0, 0.0, math.sin(0.75), math.cos(0.75))  # 1.5 rad about z


def _so3_row(x: Sequence[float]) -> bool:
    dot = abs(sum(a * b for a, b in zip(x, _SO3_OBSTACLE, strict=True)))
    return math.acos(min(dot, 1.0)) >= 0.35


def _so3_rows(X: Rows) -> NDArray[np.bool_]:
    dot = np.abs(X @ np.array(_SO3_OBSTACLE))
    return np.arccos(np.minimum(dot, 1.0)) >= 0.35


# -- se2: a rod among discs ----------------------------------------------------

_SE2_DISCS = ((0.0, 0.25, 0.3), (0.0, -0.55, 0.25))  # x, y, radius
_ROD_POINTS = (-1.0, -0.5, 0.0, 0.5, 1.0)


def _se2_row(x: Sequence[float]) -> bool:
    c, s = math.cos(x[2]), math.sin(x[2])
    for f in _ROD_POINTS:
        px, py = x[0] + 0.15 * f * c, x[1] + 0.15 * f * s
        for ox, oy, r in _SE2_DISCS:
            if (px - ox) ** 2 + (py - oy) ** 2 < r * r:
                return False
    return True


def _se2_rows(X: Rows) -> NDArray[np.bool_]:
    f = 0.15 * np.array(_ROD_POINTS)
    px = X[:, 0, None] + f * np.cos(X[:, 2, None])
    py = X[:, 1, None] + f * np.sin(X[:, 2, None])
    ok = np.ones(X.shape[0], dtype=bool)
    for ox, oy, r in _SE2_DISCS:
        ok &= np.all((px - ox) ** 2 + (py - oy) ** 2 >= r * r, axis=1)
    return ok


# -- se3: a rod through a window ----------------------------------------------

_WALL = 0.05  # half thickness of the wall x in [-0.05, 0.05]
_WINDOW = 0.15  # half side of the square window |y|, |z| < 0.15


def _rotate_x(q: Sequence[float], length: float) -> tuple[float, float, float]:
    """The body x axis times ``length``, rotated by the quaternion ``(x, y, z, w)``."""
    x, y, z, w = q
    return (
        length * (1.0 - 2.0 * (y * y + z * z)),
        length * 2.0 * (x * y + w * z),
        length * 2.0 * (x * z - w * y),
    )


def _se3_row(x: Sequence[float]) -> bool:
    ax, ay, az = _rotate_x(x[3:7], 0.2)
    for f in _ROD_POINTS:
        px, py, pz = x[0] + f * ax, x[1] + f * ay, x[2] + f * az
        if abs(px) <= _WALL and (abs(py) >= _WINDOW or abs(pz) >= _WINDOW):
            return False
    return True


def _se3_rows(X: Rows) -> NDArray[np.bool_]:
    qx, qy, qz, qw = X[:, 3], X[:, 4], X[:, 5], X[:, 6]
    ax = 0.2 * (1.0 - 2.0 * (qy * qy + qz * qz))
    ay = 0.2 * 2.0 * (qx * qy + qw * qz)
    az = 0.2 * 2.0 * (qx * qz - qw * qy)
    ok = np.ones(X.shape[0], dtype=bool)
    for f in _ROD_POINTS:
        px, py, pz = X[:, 0] + f * ax, X[:, 1] + f * ay, X[:, 2] + f * az
        ok &= ~((np.abs(px) <= _WALL) & ((np.abs(py) >= _WINDOW) | (np.abs(pz) >= _WINDOW)))
    return ok


def _se3_space() -> Any:
    space = ob.SE3StateSpace()
    space.setBounds(_box(3, -1.0, 1.0))
    return space


# -- base_arm: an SE2 base plus a 2-joint arm ---------------------------------

_BASE_DISCS = ((0.0, 0.0, 0.4),)


def _base_arm_space() -> Any:
    space = ob.CompoundStateSpace()
    base = ob.SE2StateSpace()
    base.setBounds(_box(2, -1.0, 1.0))
    arm = ob.RealVectorStateSpace(2)
    arm.setBounds(-1.5, 1.5)
    space.addSubspace(base, 1.0)
    space.addSubspace(arm, 0.5)
    return space


def _base_arm_row(x: Sequence[float]) -> bool:
    # the arm's tip sits 0.2 (cos q1 + cos(q1 + q2)) ahead of the base, along its heading
    reach = 0.2 * (math.cos(x[3]) + math.cos(x[3] + x[4]))
    tx, ty = x[0] + reach * math.cos(x[2]), x[1] + reach * math.sin(x[2])
    for ox, oy, r in _BASE_DISCS:
        if (x[0] - ox) ** 2 + (x[1] - oy) ** 2 < r * r or (tx - ox) ** 2 + (ty - oy) ** 2 < r * r:
            return False
    return True


def _base_arm_rows(X: Rows) -> NDArray[np.bool_]:
    reach = 0.2 * (np.cos(X[:, 3]) + np.cos(X[:, 3] + X[:, 4]))
    tx, ty = X[:, 0] + reach * np.cos(X[:, 2]), X[:, 1] + reach * np.sin(X[:, 2])
    ok = np.ones(X.shape[0], dtype=bool)
    for ox, oy, r in _BASE_DISCS:
        ok &= (X[:, 0] - ox) ** 2 + (X[:, 1] - oy) ** 2 >= r * r
        ok &= (tx - ox) ** 2 + (ty - oy) ** 2 >= r * r
    return ok


# -- arm7: a planar arm of 7 continuous joints ----------------------------------

_ARM_LINK = 0.14
_ARM_DISCS = ((0.55, 0.45, 0.2), (-0.5, -0.5, 0.25), (0.0, 0.75, 0.15))


def _arm7_space() -> Any:
    space = ob.CompoundStateSpace()
    for _ in range(7):
        space.addSubspace(ob.SO2StateSpace(), 1.0)
    return space


def _arm7_row(x: Sequence[float]) -> bool:
    px = py = angle = 0.0
    for q in x:
        angle += q
        for f in (0.5, 1.0):
            cx, cy = px + f * _ARM_LINK * math.cos(angle), py + f * _ARM_LINK * math.sin(angle)
            for ox, oy, r in _ARM_DISCS:
                if (cx - ox) ** 2 + (cy - oy) ** 2 < r * r:
                    return False
        px, py = cx, cy
    return True


def _arm7_rows(X: Rows) -> NDArray[np.bool_]:
    angle = np.cumsum(X, axis=1)
    dx, dy = _ARM_LINK * np.cos(angle), _ARM_LINK * np.sin(angle)
    ex, ey = np.cumsum(dx, axis=1), np.cumsum(dy, axis=1)
    cx = np.concatenate([ex - 0.5 * dx, ex], axis=1)
    cy = np.concatenate([ey - 0.5 * dy, ey], axis=1)
    ok = np.ones(X.shape[0], dtype=bool)
    for ox, oy, r in _ARM_DISCS:
        ok &= np.all((cx - ox) ** 2 + (cy - oy) ** 2 >= r * r, axis=1)
    return ok


def _quat_z(angle: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(angle / 2.0), math.cos(angle / 2.0))


def _se2_space() -> Any:
    space = ob.SE2StateSpace()
    space.setBounds(_box(2, -1.0, 1.0))
    return space


PROBLEMS: dict[str, SpaceProblem] = {
    p.name: p
    for p in (
        SpaceProblem("so2", ob.SO2StateSpace, _so2_row, _so2_rows, (1.0,), ((-1.0,), (0.7,))),
        SpaceProblem(
            "so3",
            ob.SO3StateSpace,
            _so3_row,
            _so3_rows,
            (0.0, 0.0, 0.0, 1.0),
            (_quat_z(3.0), _quat_z(-2.9)),
        ),
        SpaceProblem(
            "se2",
            _se2_space,
            _se2_row,
            _se2_rows,
            (-0.7, 0.0, 3.0),
            ((0.7, 0.0, -3.0), (0.7, 0.8, 1.5)),
        ),
        SpaceProblem(
            "se3",
            _se3_space,
            _se3_row,
            _se3_rows,
            (-0.6, 0.0, 0.0, *_quat_z(math.pi / 2)),
            ((0.6, 0.0, 0.0, *_quat_z(math.pi / 2)), (0.6, 0.6, 0.6, *_quat_z(0.0))),
        ),
        SpaceProblem(
            "base_arm",
            _base_arm_space,
            _base_arm_row,
            _base_arm_rows,
            (-0.8, 0.0, 0.0, 0.0, 0.0),
            ((0.8, 0.0, 0.0, 1.0, -1.0), (0.8, 0.8, 1.0, 1.0, -1.0)),
        ),
        SpaceProblem(
            "arm7",
            _arm7_space,
            _arm7_row,
            _arm7_rows,
            (0.0,) * 7,
            ((math.pi - 0.2, 0.3, -0.3, 0.3, -0.3, 0.3, -0.3), (1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)),
        ),
    )
}


def problem(name: str) -> SpaceProblem:
    """The problem called ``name``; InvalidInputError naming the valid ones otherwise."""
    if name not in PROBLEMS:
        raise InvalidInputError(f"unknown space problem {name!r}; valid: {sorted(PROBLEMS)}")
    return PROBLEMS[name]
