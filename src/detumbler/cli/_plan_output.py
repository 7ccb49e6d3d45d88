"""Files written by ``detumbler plan --out DIR`` (CSV, JSON, PNG figures) and ``--html FILE``.

Everything is built in memory (:func:`build_outputs`); ``detumbler plan`` then
writes it as one set with :func:`detumbler.output.write_folder`: a temporary
sibling folder replaces ``DIR`` as a whole, so ``DIR`` never mixes two runs
and a failed run leaves no half-written output.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from detumbler.cli._figures import figure, panels, png
from detumbler.errors import InvalidInputError
from detumbler.output import (
    MARKER,
    PAGE_SIGNATURE,
    check_folder,
    check_page,
    staged,
    write_folder,
)

if TYPE_CHECKING:
    from detumbler.dynamics.attitude import PlatformAttitude
    from detumbler.dynamics.loads import Loads
    from detumbler.params import RobotParameters
    from detumbler.planning.problem import DeploymentProblem
    from detumbler.planning.trajectory import Trajectory
    from detumbler.protocol import PlanResult


#: Every name :func:`build_outputs` may write; ``--html`` inside ``--out`` must avoid them.
OUTPUT_NAMES = (
    "plan.json",
    "path.csv",
    "path.png",
    "trajectory.csv",
    "trajectory.png",
    "torques.csv",
    "torques.png",
    "attitude.csv",
    "attitude.png",
)


def check_paths(out: str | None, html: str | None) -> tuple[Path | None, str | None]:
    """Check ``--out DIR`` and ``--html FILE`` before planning.

    A page inside ``DIR`` becomes part of the set written there (so that
    ``--out run --html run/deployment.html`` works in a fresh folder); any
    other page must go into an existing, writable folder.

    Args:
        out: the ``--out`` argument, or ``None``.
        html: the ``--html`` argument, or ``None``.

    Returns:
        ``(folder, page)``: ``DIR`` as an absolute path (``None`` without
        ``--out``) and the page's name inside it (``None`` when the page lies
        elsewhere or there is none).

    Raises:
        InvalidInputError: a path that cannot be written, ``DIR`` holding
            files detumbler did not write, or a page that is ``DIR`` itself
            or one of the set's files.
    """
    folder = None if out is None else check_folder(out, "--out")
    if html is None:
        return folder, None
    page = Path(os.path.abspath(html)) if html and "\0" not in html else None
    if folder is None or page is None or folder not in (page, *page.parents):
        check_page(html)
        return folder, None
    if page == folder:
        raise InvalidInputError(
            f"--html {html}: is the --out folder; give a file such as {out}/deployment.html"
        )
    name = page.relative_to(folder).as_posix()
    if name in OUTPUT_NAMES or name == MARKER:
        raise InvalidInputError(
            f"--html {html}: would overwrite {name} of --out {out}; give another file name, "
            f"such as {out}/deployment.html"
        )
    return folder, name


def write_all(
    out: Path | None,
    html: str | None,
    page_in_out: str | None,
    problem: DeploymentProblem,
    result: PlanResult,
    traj: Trajectory | None,
    report: dict[str, Any],
    speed: float,
    loads: Loads | None = None,
    attitude: PlatformAttitude | None = None,
    floating: bool = False,
    params: RobotParameters | None = None,
) -> None:
    """Build every output of ``detumbler plan`` in memory, then write them all or none.

    Args:
        out: the ``--out`` folder (from :func:`check_paths`), or ``None``.
        html: the ``--html`` page, or ``None``.
        page_in_out: the page's name inside ``out`` (from :func:`check_paths`).
        problem: the planning problem.
        result: the planner's result.
        traj: the timed path, or ``None`` (no trajectory or torque files).
        report: the summary written as plan.json.
        speed: the page's animation speed-up over real time.
        loads: ``trajectory_loads`` of ``traj``, if already computed.
        attitude: the platform's attitude along ``traj`` (attitude files), if computed.
        floating: the page shows the free-floating platform turning.
        params: the floating robot's parameters (``--panel-offset``,
            ``--platform-inertia-scale``); ``None``: the paper's.

    Raises:
        InvalidInputError: a write failed; nothing was written then.
    """
    page = None
    if html is not None:
        from detumbler.viewer.plan_page import plan_page_html

        page = plan_page_html(
            problem, result, traj, speed=speed, floating=floating, params=params
        ).encode()
    files: dict[str, bytes] = {}
    if out is not None:
        from detumbler.dynamics.loads import trajectory_loads

        if loads is None and traj is not None:
            loads = trajectory_loads(traj, lift=problem.to_full)
        files = build_outputs(problem, result, traj, report, loads, attitude)
        if page is not None and page_in_out is not None:
            files[page_in_out] = page
    with contextlib.ExitStack() as stack:
        # A page outside --out waits beside its target until the set is in place.
        if html is not None and page is not None and page_in_out is None:
            stack.enter_context(staged(html, page, "HTML page", PAGE_SIGNATURE.encode()))
        if out is not None:
            write_folder(out, files, "--out")


def build_outputs(
    problem: DeploymentProblem,
    result: PlanResult,
    traj: Trajectory | None,
    report: dict[str, Any],
    loads: Loads | None = None,
    attitude: PlatformAttitude | None = None,
) -> dict[str, bytes]:
    """Build plan.json, path.csv/png (fig. 11), trajectory.csv/png (fig. 12), torques.csv/png.

    The trajectory files need ``traj``, the torque files ``loads``, the
    platform attitude files (attitude.csv/png) ``attitude``.

    Returns:
        File name to content, for :func:`detumbler.output.write_folder`.
    """
    files: dict[str, bytes] = {
        "plan.json": json.dumps(report, indent=1).encode(),
        "path.csv": _csv(["q1", "q2", "q3"][: result.path.shape[1]], result.path),
        "path.png": _figure_path(problem, result),
    }
    if traj is not None:
        t = traj.grid(20)
        q, v, a = traj.sample(t)
        d = q.shape[1]
        cols = ["t"] + [f"{p}{j + 1}" for p in ("q", "v", "a") for j in range(d)]
        files["trajectory.csv"] = _csv(cols, np.column_stack([t, q, v, a]))
        files["trajectory.png"] = _figure_trajectory(traj, t, q, v, a)
    if loads is not None:
        cols = ["t"] + [f"tau{j + 1}" for j in range(6)]
        cols += [f"tau_floating{j + 1}" for j in range(6)]
        cols += ["fx", "fy", "fz", "mx", "my", "mz"]
        table = np.column_stack([loads.t, loads.tau, loads.tau_floating, loads.platform_wrench])
        files["torques.csv"] = _csv(cols, table)
        files["torques.png"] = _figure_torques(loads)
    if attitude is not None:
        cols = ["t", "qx", "qy", "qz", "qw", "angle", "wx", "wy", "wz"]
        table = np.column_stack(
            [attitude.t, attitude.quaternion, attitude.angles(), attitude.omega]
        )
        files["attitude.csv"] = _csv(cols, table)
        files["attitude.png"] = _figure_attitude(attitude)
    return files


def _csv(header: list[str], rows: np.ndarray) -> bytes:
    buf = io.StringIO()
    np.savetxt(buf, rows, delimiter=",", header=",".join(header), comments="", fmt="%.10g")
    return buf.getvalue().encode()


def _figure_path(problem: DeploymentProblem, result: PlanResult) -> bytes:
    """Path in (q1, q2, q3) with the valid region (paper fig. 11).

    Left: the path in 3-D between the boundary planes q2 + q3 = 0 and pi of
    eq. (29). Right: its (q2, q3) projection over the valid polygon, where the
    constraints of eqs. (27)-(29) are straight lines.
    """
    pi = math.pi
    fig = figure(figsize=(11.0, 4.8))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    # the valid set (29) is a prism over q1: 0 <= q2 <= pi, 0 <= q2 + q3 <= pi
    g1, g2 = np.meshgrid(np.linspace(-pi, pi, 2), np.linspace(0, pi, 2))
    for off in (0.0, pi):
        ax.plot_surface(g1, g2, off - g2, alpha=0.15, color="tab:green")
    ax2 = fig.add_subplot(1, 2, 2)
    polygon = np.array([[0.0, 0.0], [0.0, pi], [pi, 0.0], [pi, -pi]])
    ax2.fill(polygon[:, 0], polygon[:, 1], color="tab:green", alpha=0.15, label="valid (27)-(29)")
    P = result.path
    if P.shape[0] and P.shape[1] >= 3:
        ax.plot(P[:, 0], P[:, 1], P[:, 2], "-o", color="tab:red", ms=3, label="path")
        ax.plot(*np.array([P[0, :3], P[-1, :3]]).T, "--", color="0.4", lw=1, label="straight line")
        ax.scatter(*P[0, :3], color="k", s=30, label="start")
        ax.scatter(*P[-1, :3], color="tab:blue", s=30, label="goal")
        ax.legend(loc="upper left", fontsize=8)
        ax2.plot(P[:, 1], P[:, 2], "-o", color="tab:red", ms=3, label="path")
        ax2.plot(P[[0, -1], 1], P[[0, -1], 2], "--", color="0.4", lw=1, label="straight line")
        ax2.scatter(P[0, 1], P[0, 2], color="k", s=30, zorder=3)
        ax2.scatter(P[-1, 1], P[-1, 2], color="tab:blue", s=30, zorder=3)
    ax.set_xlabel("q1 [rad]")
    ax.set_ylabel("q2 [rad]")
    ax.set_zlabel("q3 [rad]")
    ax2.set_xlabel("q2 [rad]")
    ax2.set_ylabel("q3 [rad]")
    ax2.set_aspect("equal")
    ax2.grid(alpha=0.3)
    ax2.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"path, cost {result.cost:.4f} rad" if result.solved else "no path")
    return png(fig)


def _figure_trajectory(
    traj: Trajectory,
    t: NDArray[np.float64],
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    a: NDArray[np.float64],
) -> bytes:
    """Joint angle, speed and acceleration against time (paper fig. 12), degrees."""
    fig, axes = panels(3)
    for ax, y, label in zip(axes, (q, v, a), ("q [deg]", "v [deg/s]", "a [deg/s^2]"), strict=True):
        for j in range(y.shape[1]):
            ax.plot(t, np.degrees(y[:, j]), label=f"q{j + 1}")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].plot(traj.t, np.degrees(traj.knots), "k.", ms=4)
    axes[1].axhline(math.degrees(traj.omega_max), color="k", ls="--", lw=0.8)
    axes[1].axhline(-math.degrees(traj.omega_max), color="k", ls="--", lw=0.8)
    axes[0].legend(ncol=3, fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return png(fig)


def _figure_torques(loads: Loads) -> bytes:
    """Joint torques (fixed and free-floating platform) and the platform reaction."""
    fig, axes = panels(3)
    for j in range(6):
        axes[0].plot(loads.t, loads.tau[:, j], label=f"tau{j + 1}")
        axes[1].plot(loads.t, loads.tau_floating[:, j], label=f"tau{j + 1}")
    for j, name in enumerate(("fx [N]", "fy [N]", "fz [N]", "mx [N m]", "my [N m]", "mz [N m]")):
        axes[2].plot(loads.t, loads.platform_wrench[:, j], label=name)
    axes[0].set_ylabel("tau, fixed [N m]")
    axes[1].set_ylabel("tau, floating [N m]")
    axes[2].set_ylabel("platform wrench")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(ncol=3, fontsize=7)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return png(fig)


def _figure_attitude(att: PlatformAttitude) -> bytes:
    """The free-floating platform's rotation from its start and its rate against time, degrees."""
    fig, axes = panels(3)
    # rotation vector (axis times angle) of the attitude quaternion, per component
    q = att.quaternion * np.where(att.quaternion[:, 3:] < 0, -1.0, 1.0)
    s = np.linalg.norm(q[:, :3], axis=1)
    angle = att.angles()
    rotvec = q[:, :3] * np.divide(angle, s, out=np.full_like(s, 2.0), where=s > 1e-12)[:, None]
    axes[0].plot(att.t, np.degrees(angle), "k")
    axes[0].set_ylabel("rotation [deg]")
    for j, name in enumerate("xyz"):
        axes[1].plot(att.t, np.degrees(rotvec[:, j]), label=f"about {name}")
        axes[2].plot(att.t, np.degrees(att.omega[:, j]), label=f"omega {name}")
    axes[1].set_ylabel("rotation vector [deg]")
    axes[2].set_ylabel("rate [deg/s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    axes[2].legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(
        f"free-floating platform, zero momentum: ends {math.degrees(att.angle):.3f} deg "
        "from its start"
    )
    fig.tight_layout()
    return png(fig)
