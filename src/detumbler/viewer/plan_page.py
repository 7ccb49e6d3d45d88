"""The page of a planned deployment: a problem and the planner's result on a :class:`Viewer`.

:func:`add_plan` reads a :class:`~detumbler.planning.problem.DeploymentProblem`
and a :class:`~detumbler.protocol.PlanResult` and draws them through the
viewer's layer methods; :func:`plan_page_html` builds the whole page and
:func:`write_plan_page` writes it (``detumbler plan --html``).

Importing this module imports meshcat (through :mod:`~detumbler.viewer.viewer`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from detumbler.checks import positive
from detumbler.model.robot import Robot
from detumbler.output import check_page, write_page
from detumbler.protocol import HasObstacles
from detumbler.viewer.motion import TimedMotion, densify
from detumbler.viewer.viewer import Viewer

if TYPE_CHECKING:
    # Annotations only: the planning modules load numba and scipy.
    from detumbler.params import RobotParameters
    from detumbler.planning.problem import DeploymentProblem
    from detumbler.protocol import PlanResult


def add_plan(
    viewer: Viewer,
    problem: DeploymentProblem,
    result: PlanResult | None = None,
    show_trees: bool = False,
) -> None:
    """Draw a planning problem and, if given, the planner's result onto ``viewer``.

    Puts the robot at the start; :meth:`Viewer.play` a trajectory afterwards to animate it.

    Args:
        viewer: the scene to draw on.
        problem: ``start``, ``goal`` and ``to_full`` (planning space to six
            arm angles), and ``obstacles`` if it has any (a
            :class:`detumbler.planning.problem.DeploymentProblem`).
        result: a :class:`detumbler.protocol.PlanResult` or ``None``: its
            ``path`` ``(k, d)`` becomes the tip path, ``trees.samples``
            ``(n, d)`` and ``trees.parents`` ``(trees, n)`` the
            ``samples`` and ``trees`` layers.
        show_trees: whether the tree and sample layers start switched on.

    Raises:
        InvalidInputError: inputs of the wrong shape (samples and parents that
            do not fit together, say).
    """
    to_full = problem.to_full
    start = to_full(np.asarray(problem.start, dtype=float))[0]
    goal = to_full(np.asarray(problem.goal, dtype=float))[0]
    viewer.add_start_goal(start, goal)
    viewer.add_obstacles(tuple(problem.obstacles) if isinstance(problem, HasObstacles) else ())
    viewer.show(start)
    trees = getattr(result, "trees", None)
    if trees is not None:
        samples = np.asarray(trees.samples, dtype=float)
        viewer.add_samples(samples, to_full, visible=show_trees)
        if trees.parents is not None:
            viewer.add_trees(samples, trees.parents, to_full, visible=show_trees)
    waypoints = np.asarray(getattr(result, "path", np.zeros((0, 6))), dtype=float)
    if waypoints.size:
        viewer.add_tip_path(densify(to_full(waypoints)))


def plan_page_html(
    problem: DeploymentProblem,
    result: PlanResult | None = None,
    trajectory: TimedMotion | None = None,
    speed: float = 20.0,
    robot: Robot | None = None,
    show_trees: bool = False,
    floating: bool = False,
    params: RobotParameters | None = None,
) -> str:
    """The self-contained page of a planned deployment, as text (see :func:`write_plan_page`).

    Args:
        problem: the planning problem: ``start``, ``goal`` and ``to_full``
            (planning space to six arm angles); ``obstacles`` if it has any
            (a :class:`detumbler.planning.problem.DeploymentProblem`).
        result: the planner's result; its ``trees.samples`` ``(n, d)`` and
            ``trees.parents`` ``(trees, n)`` become the ``samples`` and
            ``trees`` layers, and ``path`` ``(k, d)`` is drawn when there is
            no ``trajectory``.
        trajectory: the timed motion to animate (a
            :class:`detumbler.planning.trajectory.Trajectory`, see :meth:`Viewer.play`).
        speed: animation speed-up over real time (> 0).
        robot: the robot (default: loaded).
        show_trees: whether the tree and sample layers start switched on.
        floating: show the free-floating platform turning as the arm deploys
            (zero momentum, :func:`detumbler.dynamics.attitude.platform_attitude`);
            needs a :class:`detumbler.planning.trajectory.Trajectory`.
        params: with ``floating`` and no ``robot``, the floating robot's
            parameters (panel placement, platform inertia); default the paper's.

    Returns:
        The page's HTML.

    Raises:
        InvalidInputError: ``speed`` not > 0, inputs of the wrong shape, or
            ``floating`` with a fixed-base robot or a motion that is not a
            planned trajectory.
    """
    positive("speed", speed)
    if floating and robot is None:
        from detumbler.model.robot import load_robot

        robot = load_robot("floating", params=params)
    viewer = Viewer(robot)
    add_plan(viewer, problem, result, show_trees=show_trees)
    if trajectory is not None:
        attitude = None
        if floating:
            from detumbler.dynamics.attitude import platform_attitude
            from detumbler.errors import InvalidInputError

            if not hasattr(trajectory, "grid"):
                raise InvalidInputError(
                    "floating=True needs a planned Trajectory (detumbler.planning.trajectory), "
                    f"got {type(trajectory).__name__}"
                )
            attitude = platform_attitude(
                trajectory,  # type: ignore[arg-type]
                lift=problem.to_full,
                params=params,
            ).sample
        viewer.play(trajectory, speed=speed, base_attitude=attitude)
    return viewer.html()


def write_plan_page(
    path: str | Path,
    problem: DeploymentProblem,
    result: PlanResult | None = None,
    trajectory: TimedMotion | None = None,
    **page: Any,
) -> Path:
    """Write the self-contained page of a planned deployment (``detumbler plan --html``).

    The page is written whole or not at all (a temporary file renamed over ``path``).

    Args:
        path: the HTML file to write.
        problem: the planning problem (see :func:`plan_page_html`).
        result: the planner's result (see :func:`plan_page_html`).
        trajectory: the timed motion to animate.
        **page: :func:`plan_page_html`'s options (``speed``, ``robot``,
            ``show_trees``, ``floating``).

    Returns:
        The path written.

    Raises:
        InvalidInputError: ``speed`` not > 0, an unwritable ``path`` or a
            file there that detumbler did not write (checked before any work),
            or inputs of the wrong shape.
    """
    check_page(path)
    html = plan_page_html(problem, result, trajectory, **page)
    return write_page(path, html)
