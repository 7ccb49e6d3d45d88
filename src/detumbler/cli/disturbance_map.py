"""``detumbler disturbance-map``: how much the floating platform turns per radian of (q2, q3).

After Dubowsky and Torres: over the paper's (q2, q3) plane (q1 and the wrist
fixed), the platform rotation per radian of joint motion in the most-turning
direction (colour; the least-turning direction turns it by zero, see
:mod:`detumbler.dynamics.disturbance_map`), the least-turning direction
(white line field), and the length-optimal and disturbance-optimal plans of
the paper query projected onto the plane.
Degrees only here: ``--q1`` in degrees; the map in deg of platform rotation
per rad of joint motion.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

#: PNG ``Software`` tag: an existing ``--out`` file is replaced only when it carries it.
SOFTWARE_TAG = "detumbler disturbance-map"
#: The PNG text chunk the tag makes (keyword, NUL, text), near the file's start.
_SIGNED = b"Software\x00" + SOFTWARE_TAG.encode()


HELP = "map of the platform's rotation per radian of (q2, q3) motion (floating base)"
"""``detumbler disturbance-map``'s line in ``detumbler --help``."""
DESCRIPTION = __doc__.splitlines()[0] if __doc__ else None
"""The head of ``detumbler disturbance-map --help``."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``detumbler disturbance-map`` (see ``main.add_command``)."""
    p.add_argument("--out", required=True, metavar="FILE.png", help="the PNG to write")
    p.add_argument("--q1", type=float, default=0.0, help="fixed q1 [deg] (default 0)")
    p.add_argument(
        "--grid",
        type=int,
        default=61,
        metavar="POINTS",
        help="grid points along q2 and along q3 (3..1001; default 61)",
    )
    # the former name of --grid (unlike plan's --resolution, a motion step [rad]), hidden
    hidden = argparse.SUPPRESS
    p.add_argument("--resolution", dest="grid", type=int, default=hidden, help=hidden)
    p.add_argument(
        "--samples", type=int, default=1000, help="N of the two Bi-FMT* plans drawn (default 1000)"
    )
    p.add_argument(
        "--disturbance-weight",
        type=float,
        default=math.inf,
        metavar="W",
        help="weight of the disturbance-optimal plan: length + W * rotation (default inf: "
        "rotation only)",
    )


def check_out(out: str) -> Path:
    """Refuse a path that cannot be written, or an existing file detumbler did not write.

    Raises:
        InvalidInputError: not a writable ``.png`` path, or a file there without
            the :data:`SOFTWARE_TAG` of an earlier run.
    """
    from detumbler.errors import InvalidInputError
    from detumbler.output import check_writable

    if not out.lower().endswith(".png"):
        raise InvalidInputError(f"--out {out}: give a .png file name")
    return check_writable(out, "disturbance map", _SIGNED)


def run(args: argparse.Namespace) -> int:
    """Check, compute, plan, draw, write; returns the exit code."""
    from detumbler.errors import InvalidInputError
    from detumbler.output import staged
    from detumbler.planning.options import sample_count

    path = check_out(args.out)
    if not math.isfinite(args.q1):
        raise InvalidInputError(f"--q1 must be a finite angle [deg], got {args.q1}")
    if not 3 <= args.grid <= 1001:
        raise InvalidInputError(f"--grid must be in [3, 1001] grid points, got {args.grid}")
    try:
        sample_count(args.samples)
    except InvalidInputError as exc:
        raise InvalidInputError(f"--{exc}") from exc
    if not args.disturbance_weight >= 0:
        raise InvalidInputError(
            f"--disturbance-weight must be >= 0 (or inf), got {args.disturbance_weight}"
        )
    from detumbler.dynamics.disturbance_map import disturbance_map

    dmap = disturbance_map(math.radians(args.q1), args.grid)
    paths = _plans(args.samples, args.disturbance_weight)
    data = _figure(dmap, paths)
    with staged(path, data, "disturbance map", _SIGNED):
        pass
    print(f"wrote {path}")
    return 0


def _plans(samples: int, weight: float) -> dict[str, Any]:
    """Length-optimal and disturbance-optimal Bi-FMT* plans of the paper query, with stats."""
    from detumbler.dynamics.attitude import platform_attitude
    from detumbler.errors import TrajectoryError
    from detumbler.planning.bifmt import BiFMTStar
    from detumbler.planning.objectives import PathLength, PlatformDisturbance
    from detumbler.planning.problem import DeploymentProblem
    from detumbler.planning.trajectory import time_path

    problem = DeploymentProblem.paper()
    out: dict[str, Any] = {}
    label = "rotation only" if math.isinf(weight) else f"length + {weight:g} x rotation"
    for name, objective in (
        ("length-optimal", PathLength()),
        (f"disturbance-optimal ({label})", PlatformDisturbance.for_problem(problem, weight=weight)),
    ):
        result = BiFMTStar(samples=samples, seed=0, objective=objective).plan(problem)
        if not result.solved:
            continue
        try:
            traj = time_path(result.path, T_plan=1e5, problem=problem)
            angle = math.degrees(platform_attitude(traj, lift=problem.to_full).angle)
        except TrajectoryError:
            angle = math.nan
        out[name] = (result.path, PathLength().path_cost(result.path), angle)
    return out


def _figure(dmap: Any, paths: dict[str, Any]) -> bytes:
    import numpy as np

    from detumbler.cli._figures import figure, png

    fig = figure(figsize=(7.0, 8.0))
    ax = fig.add_subplot()
    per_rad = np.degrees(dmap.sigma_max)
    mesh = ax.pcolormesh(dmap.q2, dmap.q3, per_rad, shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="platform rotation, most-turning direction [deg/rad]")
    least = float(np.degrees(np.nanmax(dmap.sigma_min)))
    step = max(1, dmap.q2.shape[0] // 20)
    G2, G3 = np.meshgrid(dmap.q2, dmap.q3)
    sl = (slice(None, None, step), slice(None, None, step))
    D = dmap.direction
    mask = dmap.valid[sl]
    ax.quiver(
        G2[sl][mask],
        G3[sl][mask],
        D[sl][..., 0][mask],
        D[sl][..., 1][mask],
        color="w",
        headwidth=0,
        headlength=0,
        headaxislength=0,
        pivot="middle",
        scale=30,
        width=0.003,
        label=f"least-turning direction (turns it {least:.0e} deg/rad)",
    )
    colours = ("tab:red", "tab:orange")
    for (name, (P, length, angle)), c in zip(paths.items(), colours, strict=False):
        ax.plot(
            P[:, 1],
            P[:, 2],
            "-o",
            color=c,
            ms=3,
            lw=2,
            label=f"{name}: {length:.2f} rad, platform ends {angle:.2f} deg",
        )
    polygon = np.array([[0.0, 0.0], [0.0, math.pi], [math.pi, 0.0], [math.pi, -math.pi], [0, 0]])
    ax.plot(polygon[:, 0], polygon[:, 1], "k-", lw=1)
    ax.set_xlabel("q2 [rad]")
    ax.set_ylabel("q3 [rad]")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.9)
    ax.set_title(
        f"free-floating platform, zero momentum; map at q1 = {math.degrees(dmap.q1):g} deg, "
        "wrist (0, 90, 0) deg\npaths: paper query (q1 from 45 to 0 deg), projected",
        fontsize=9,
    )
    fig.tight_layout()
    return png(fig, SOFTWARE_TAG)
