"""``detumbler simulate``: the paper's model check of section 4.1 (figures 6-9).

The paper drove its arm from q0 = (0, 0, 0, 90, 90, 0) deg at rest with 0.1 N m
on every joint (table 4) and compared ADAMS with its MATLAB model; its text gives
no duration, so the default 10 s (``--duration``) is this project's choice. Here the two
are the hand-derived Lagrangian model (eqs. 11-19) and Pinocchio's ABA on the
URDF, both integrated by scipy's DOP853 at the stated tolerances.

With ``--base floating`` both models float (platform and panels free, zero
total momentum): the hand-derived side is then the zero-momentum reduction of
the Lagrangian model (:mod:`detumbler.dynamics.lagrangian_floating`), the other
Pinocchio's ABA on the free-flyer model. The command also prints how far the
floating arm drifts from the fixed-base one: the platform's reaction.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from detumbler.dynamics.simulation import SimulationResult

PAPER_Q0_DEG = (0.0, 0.0, 0.0, 90.0, 90.0, 0.0)
PAPER_TAU = (0.1,) * 6
FILES = (
    "hand.csv",
    "pinocchio.csv",
    "simulation.json",
    "joint_angles.png",
    "joint_velocities.png",
    "deviation.png",
)


def positive_number(text: str) -> float:
    """Argument type: a finite number > 0 (argparse names the flag in its error).

    Raises:
        argparse.ArgumentTypeError: ``text`` is not such a number.
    """
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


MAX_SAMPLES = 10_000_000
"""Most output samples ``--samples`` accepts (each is 12 floats per model)."""


def _bounded_int(lo: int, hi: int | None = None) -> Callable[[str], int]:
    """Argument type: an integer in [lo, hi] (argparse names the flag in its error)."""
    wanted = f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {hi}]"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}") from exc
        if value < lo or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}")
        return value

    return parse


sample_count = _bounded_int(2, MAX_SAMPLES)
"""Argument type of ``--samples``: an integer in [2, :data:`MAX_SAMPLES`]."""
step_count = _bounded_int(1)
"""Argument type of ``--max-steps``: an integer >= 1."""


HELP = "integrate the hand-derived model and Pinocchio's ABA (paper section 4.1)"
"""``detumbler simulate``'s line in ``detumbler --help``."""
DESCRIPTION = __doc__
"""The head of ``detumbler simulate --help``."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``detumbler simulate`` (see :func:`~detumbler.cli.main.add_command`)."""
    six_joints = (
        ("--q0", PAPER_Q0_DEG, "DEG", "initial joint angles [deg] (default: 0 0 0 90 90 0)"),
        ("--v0", (0.0,) * 6, "DEG_S", "initial joint velocities [deg/s] (default: at rest)"),
        ("--tau", PAPER_TAU, "NM", "constant joint torques [N m] (default: 0.1 on every joint)"),
    )
    for flag, default, metavar, text in six_joints:
        p.add_argument(flag, nargs=6, type=float, default=default, metavar=metavar, help=text)
    p.add_argument(
        "--duration",
        type=positive_number,
        default=10.0,
        metavar="S",
        help="simulated time [s] (default: 10)",
    )
    p.add_argument(
        "--base",
        choices=("fixed", "floating"),
        default="fixed",
        help="Pinocchio's base: fixed platform or free-flyer",
    )
    p.add_argument(
        "--samples",
        type=sample_count,
        default=1001,
        help="output samples from 0 to --duration (default: 1001)",
    )
    p.add_argument(
        "--rtol",
        type=positive_number,
        default=1e-10,
        help="integrator relative tolerance (default: 1e-10)",
    )
    p.add_argument(
        "--atol",
        type=positive_number,
        default=1e-12,
        help="integrator absolute tolerance (default: 1e-12)",
    )
    p.add_argument(
        "--max-steps",
        type=step_count,
        default=None,
        help="right-hand-side evaluations per model before giving up "
        "(default: 100000; the default 10 s run takes about 335)",
    )
    p.add_argument(
        "--time-limit",
        type=positive_number,
        default=None,
        help="wall time per model before giving up [s] (default: none)",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        help="write CSV, JSON and PNG figures into DIR (a rerun replaces its files as a set)",
    )


def run(args: argparse.Namespace) -> int:
    """Run both models, print the largest deviation, write ``--out`` files."""
    from detumbler.dynamics.simulation import simulate
    from detumbler.output import check_folder, write_folder

    # Fail before simulating, so nothing is written half-way.
    out = None if args.out is None else check_folder(args.out, "--out")
    q0, v0 = np.deg2rad(args.q0), np.deg2rad(args.v0)
    times = np.linspace(0.0, args.duration, args.samples)
    common: dict[str, Any] = {"rtol": args.rtol, "atol": args.atol, "t_eval": times}
    if args.max_steps is not None:
        common["max_nfev"] = args.max_steps
    if args.time_limit is not None:
        common["time_limit"] = args.time_limit
    if sys.stderr.isatty():  # a progress line on long runs, never into captured logs
        common["progress"] = _progress_line(args.duration)
    hand = simulate(q0, v0, args.tau, args.duration, "hand", args.base, **common)
    ref = simulate(q0, v0, args.tau, args.duration, "pinocchio", args.base, **common)
    dq, dv = np.rad2deg(np.abs(hand.q - ref.q)), np.rad2deg(np.abs(hand.v - ref.v))
    what = f"hand-derived vs Pinocchio ABA, {args.base} base"
    print(f"{what}, {args.duration:g} s, DOP853 rtol={args.rtol:g} atol={args.atol:g}")
    print(
        f"{'joint':>5} {'q_end hand [deg]':>17} {'q_end pin [deg]':>16} {'max |dq| [deg]':>15}"
        f" {'max |dv| [deg/s]':>17}"
    )
    for j in range(6):
        print(
            f"{j + 1:>5} {np.rad2deg(hand.q[-1, j]):>17.6f} {np.rad2deg(ref.q[-1, j]):>16.6f}"
            f" {dq[:, j].max():>15.3e} {dv[:, j].max():>17.3e}"
        )
    print(f"largest deviation: {dq.max():.3e} deg, {dv.max():.3e} deg/s")
    reaction = None
    if args.base == "floating":
        fixed = simulate(q0, v0, args.tau, args.duration, "pinocchio", "fixed", **common)
        reaction = float(np.rad2deg(np.abs(ref.q - fixed.q)).max())
        print(f"platform reaction: floating vs fixed base differ by up to {reaction:.3e} deg")
    if out is not None:
        files = _build_outputs(args, hand, ref, reaction)
        write_folder(out, files, "--out")
        print(f"wrote {', '.join(sorted(files))} to {args.out}")
    return 0


def _progress_line(duration: float) -> Callable[[float, int], None]:
    """A callback that redraws ``t / duration`` on stderr's line (a terminal only)."""

    def show(t: float, nfev: int) -> None:
        print(f"\r  t = {t:.4g} / {duration:g} s, {nfev} evaluations", end="", file=sys.stderr)

    return show


def _csv(res: SimulationResult) -> bytes:
    cols = ["t_s"] + [f"q{j}_rad" for j in range(1, 7)] + [f"v{j}_rad_s" for j in range(1, 7)]
    parts = [res.t[:, None], res.q, res.v]
    if res.base_q is not None and res.base_v is not None:
        cols += ["base_x_m", "base_y_m", "base_z_m", "base_qx", "base_qy", "base_qz", "base_qw"]
        cols += ["base_vx_m_s", "base_vy_m_s", "base_vz_m_s"]
        cols += ["base_wx_rad_s", "base_wy_rad_s", "base_wz_rad_s"]
        parts += [res.base_q, res.base_v]
    buf = io.StringIO()
    np.savetxt(
        buf, np.hstack(parts), delimiter=",", header=",".join(cols), comments="", fmt="%.17g"
    )
    return buf.getvalue().encode()


def _build_outputs(
    args: argparse.Namespace,
    hand: SimulationResult,
    ref: SimulationResult,
    reaction: float | None,
) -> dict[str, bytes]:
    def record(res: SimulationResult) -> dict[str, Any]:
        out = {
            "model": res.model,
            "base": res.base,
            "nfev": res.nfev,
            "q_rad": res.q.tolist(),
            "v_rad_s": res.v.tolist(),
        }
        if res.base_q is not None and res.base_v is not None:
            out["base_q"] = res.base_q.tolist()
            out["base_v"] = res.base_v.tolist()
        return out

    summary = {
        "scenario": "paper section 4.1",
        "settings": {
            "q0_deg": list(args.q0),
            "v0_deg_s": list(args.v0),
            "tau_Nm": list(args.tau),
            "duration_s": args.duration,
            "base": args.base,
            "method": hand.method,
            "rtol": args.rtol,
            "atol": args.atol,
        },
        "max_deviation": {
            "q_deg": float(np.rad2deg(np.abs(hand.q - ref.q)).max()),
            "v_deg_s": float(np.rad2deg(np.abs(hand.v - ref.v)).max()),
        },
        "floating_vs_fixed_q_deg": reaction,
        "t_s": hand.t.tolist(),
        "hand": record(hand),
        "pinocchio": record(ref),
    }
    files = {
        "hand.csv": _csv(hand),
        "pinocchio.csv": _csv(ref),
        "simulation.json": json.dumps(summary, indent=1).encode(),
    }
    files.update(_figures(hand, ref, args.base))
    return files


def _figures(hand: SimulationResult, ref: SimulationResult, base: str) -> dict[str, bytes]:
    from detumbler.cli._figures import figure, png

    label = f"Pinocchio ABA ({base} base)"
    pngs: dict[str, bytes] = {}
    for name, attr, unit in (
        ("joint_angles.png", "q", "deg"),
        ("joint_velocities.png", "v", "deg/s"),
    ):
        fig = figure(figsize=(8, 5), layout="constrained")
        ax = fig.add_subplot()
        for j in range(6):
            line = ax.plot(hand.t, np.rad2deg(getattr(hand, attr)[:, j]), label=f"q{j + 1} hand")
            ax.plot(
                ref.t,
                np.rad2deg(getattr(ref, attr)[:, j]),
                "--",
                color=line[0].get_color(),
                label=f"q{j + 1} {label}",
            )
        what = "angles" if attr == "q" else "velocities"
        ax.set(
            xlabel="t [s]",
            ylabel=f"{attr} [{unit}]",
            title=f"Joint {what}: hand (solid) vs {label}",
        )
        ax.grid(True, alpha=0.3)
        ax.legend(ncols=2, fontsize="small")
        pngs[name] = png(fig)
    fig = figure(figsize=(8, 5), layout="constrained")
    ax = fig.add_subplot()
    floor = 1e-16
    for j in range(6):
        dev = np.rad2deg(np.abs(hand.q[:, j] - ref.q[:, j]))
        ax.semilogy(hand.t, np.maximum(dev, floor), label=f"q{j + 1}")
    ax.set(xlabel="t [s]", ylabel="|q_hand - q_pin| [deg]", title=f"Deviation: hand vs {label}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(ncols=3, fontsize="small")
    pngs["deviation.png"] = png(fig)
    return pngs
