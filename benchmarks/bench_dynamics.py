"""Time the hand-derived dynamics against Pinocchio, and ``detumbler simulate``.

Run: ``python benchmarks/bench_dynamics.py [--configs N] [--repeat R] [--runs K]``.
Prints a Markdown table of median microseconds per call (each configuration's
time is the mean of ``R`` back-to-back calls; the median is over ``N`` random
configurations) and the median wall time of ``K`` runs of ``detumbler simulate``
with its default arguments (paper section 4.1: 10 s, both models).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from detumbler.dynamics.lagrangian import LagrangianArm
from detumbler.model.robot import load_robot


def cpu_name() -> str:
    """The CPU's model name where Linux tells it, else the machine type."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


def median_us(
    fn: Callable[[np.ndarray, np.ndarray, np.ndarray], object], states: np.ndarray, repeat: int
) -> float:
    """Median over states of the mean time of ``repeat`` calls, in microseconds."""
    times = []
    for q, v, a in states:
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn(q, v, a)
        times.append((time.perf_counter() - t0) / repeat)
    return 1e6 * statistics.median(times)


def simulate_wall_s(runs: int) -> float:
    """Median wall time [s] of ``detumbler simulate`` (default arguments) in a subprocess."""
    walls = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "detumbler", "simulate"], check=True, stdout=subprocess.DEVNULL
        )
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def main() -> None:
    """Parse the options, time every pair of functions and print the Markdown table.

    Draws ``--configs`` states ``(q, v, a)`` uniformly in [-pi, pi] (seed 0), times
    the hand-derived mass matrix, inverse and forward dynamics against ``pin.crba``,
    ``pin.rnea`` and ``pin.aba`` on the fixed-base robot with :func:`median_us`, then
    the wall time of ``detumbler simulate`` with :func:`simulate_wall_s`.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configs", type=int, default=1000, help="random (q, v, a) samples")
    parser.add_argument("--repeat", type=int, default=20, help="calls per sample")
    parser.add_argument("--runs", type=int, default=3, help="runs of detumbler simulate")
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    states = rng.uniform(-np.pi, np.pi, (args.configs, 3, 6))
    arm = LagrangianArm()
    robot = load_robot("fixed")
    m, d = robot.model, robot.data
    rows = [
        (
            "mass matrix",
            "LagrangianArm.mass_matrix",
            lambda q, v, a: arm.mass_matrix(q),
            "pin.crba",
            lambda q, v, a: pin.crba(m, d, q),
        ),
        (
            "inverse dynamics",
            "LagrangianArm.inverse_dynamics",
            arm.inverse_dynamics,
            "pin.rnea",
            lambda q, v, a: pin.rnea(m, d, q, v, a),
        ),
        (
            "forward dynamics",
            "LagrangianArm.forward_dynamics",
            arm.forward_dynamics,
            "pin.aba",
            lambda q, v, a: pin.aba(m, d, q, v, a),
        ),
    ]
    print(
        f"Python {platform.python_version()}, Pinocchio {pin.__version__}, "
        f"numpy {np.__version__}, {cpu_name()}"
    )
    print(f"{args.configs} random configurations x {args.repeat} calls, median per call\n")
    print("| quantity | hand-derived | median [us] | Pinocchio | median [us] | ratio |")
    print("|---|---|---:|---|---:|---:|")
    for what, hand_name, hand_fn, pin_name, pin_fn in rows:
        th, tp = median_us(hand_fn, states, args.repeat), median_us(pin_fn, states, args.repeat)
        print(f"| {what} | `{hand_name}` | {th:.1f} | `{pin_name}` | {tp:.2f} | {th / tp:.0f} |")
    wall = simulate_wall_s(args.runs)
    print(
        f"\n`detumbler simulate` (default arguments, median of {args.runs} runs): {wall:.2f} s wall"
    )


if __name__ == "__main__":
    main()
