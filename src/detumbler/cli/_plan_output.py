"""Files written by ``detumbler plan --out DIR``: CSV, JSON and PNG figures.

Everything is built in memory first and then moved into ``DIR`` through a
temporary sibling directory, so a failed run leaves no half-written output.
"""

from __future__ import annotations

import io
import json
import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from detumbler.dynamics.loads import Loads
    from detumbler.planning.problem import DeploymentProblem
    from detumbler.planning.trajectory import Trajectory
    from detumbler.protocol import PlanResult


def write_outputs(
    out: Path,
    problem: DeploymentProblem,
    result: PlanResult,
    traj: Trajectory | None,
    report: dict[str, Any],
    loads: Loads | None = None,
) -> list[Path]:
    """Write plan.json, path.csv/png (fig. 11), trajectory.csv/png (fig. 12), torques.csv/png.

    Returns:
        The paths written, inside ``out``.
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
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        for name, data in files.items():
            (tmp / name).write_bytes(data)
        out.mkdir(exist_ok=True)
        for name in files:
            os.replace(tmp / name, out / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return [out / name for name in files]


def _csv(header: list[str], rows: np.ndarray) -> bytes:
    buf = io.StringIO()
    np.savetxt(buf, rows, delimiter=",", header=",".join(header), comments="", fmt="%.10g")
    return buf.getvalue().encode()


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return buf.getvalue()


def _figure_path(problem: DeploymentProblem, result: PlanResult) -> bytes:
    """Path in (q1, q2, q3) with the valid region (paper fig. 11).

    Left: the path in 3-D between the boundary planes q2 + q3 = 0 and pi of
    eq. (29). Right: its (q2, q3) projection over the valid polygon, where the
    constraints of eqs. (27)-(29) are straight lines.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pi = math.pi
    fig = plt.figure(figsize=(11.0, 4.8))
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
    return _png(fig)


def _figure_trajectory(
    traj: Trajectory,
    t: NDArray[np.float64],
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    a: NDArray[np.float64],
) -> bytes:
    """Joint angle, speed and acceleration against time (paper fig. 12), degrees."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.0), sharex=True)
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
    return _png(fig)


def _figure_torques(loads: Loads) -> bytes:
    """Joint torques (fixed and free-floating platform) and the platform reaction."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.0), sharex=True)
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
    return _png(fig)
