"""Time per point of the scrambled Halton sampler: the odometer kernel against division.

The division kernel is the digit-by-digit definition compiled the same way
(the kernel of detumbler 0.1.0); both draw the same points, which the
script checks before timing. Runs are interleaved; medians of ``--repeats``.

    python benchmarks/bench_sampling.py [--repeats 15]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit

from detumbler.planning.sampling import _DIGITS, HaltonSampler, _radical_inverse


@njit(cache=True)
def _division_kernel(first, n, bases, perms, out):  # type: ignore[no-untyped-def]
    d = bases.shape[0]
    for c in range(d):
        b = bases[c]
        tail = np.zeros(_DIGITS + 1)
        scale = 1.0
        for _ in range(_DIGITS):
            scale /= b
        for j in range(_DIGITS - 1, -1, -1):
            tail[j] = tail[j + 1] + perms[c, j, 0] * scale
            scale *= b
        for r in range(n):
            i = first + r
            x = 0.0
            scale = 1.0 / b
            j = 0
            while i > 0 and j < _DIGITS:
                x += perms[c, j, i % b] * scale
                i //= b
                scale /= b
                j += 1
            out[r, c] = x + tail[j]


def main() -> None:
    """Print ns per point for d = 3 and 6 at n = 1e4, 1e5, 1e6."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    print("| d | n | division [ns/point] | odometer [ns/point] | ratio |")
    print("|---|---|---|---|---|")
    for d in (3, 6):
        s = HaltonSampler(np.zeros(d), np.ones(d), seed=0)
        for n in (10**4, 10**5, 10**6):
            a, b = np.empty((n, d)), np.empty((n, d))
            _division_kernel(0, n, s._bases, s._perms, a)
            _radical_inverse(0, n, s._bases, s._perms, b)
            assert np.array_equal(a, b), "the kernels disagree"
            times: dict[str, list[float]] = {"division": [], "odometer": []}
            for _ in range(args.repeats):
                for name, kernel, out in (
                    ("division", _division_kernel, a),
                    ("odometer", _radical_inverse, b),
                ):
                    t0 = time.perf_counter()
                    kernel(0, n, s._bases, s._perms, out)
                    times[name].append(time.perf_counter() - t0)
            old, new = (float(np.median(times[k])) / n * 1e9 for k in ("division", "odometer"))
            print(f"| {d} | {n:.0e} | {old:.1f} | {new:.1f} | {new / old:.3f} |")
    print(f"\nmedians of {args.repeats} interleaved repeats")


if __name__ == "__main__":
    main()
