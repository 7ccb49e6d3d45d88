"""Memory the FMT* family needs, checked against the machine before anything is allocated.

The planners hold, per graph node, its coordinates, the trees' costs, parents,
states and heap entries, its row bounds and the neighbour grid, and per
neighbour slot an index, an edge cost and an edge state
(:mod:`detumbler.planning._search`). :func:`planner_bytes` adds these up for the
slots allocated up front: all ``n k`` for a graph built whole, a share of them
for the k-nearest graph under path length, whose rows are pooled as the
wavefront reaches nodes (the pool then grows with them).
"""

from __future__ import annotations

import os
from collections.abc import Callable

from detumbler.errors import InvalidInputError

#: Bytes per neighbour slot: int32 index, float64 cost, int8 edge state.
SLOT_BYTES = 4 + 8 + 1
#: Bytes per node besides its coordinates: per tree cost, parent, state, heap key and
#: entry (1.25 per node), cost-to-go (8 + 8 + 1 + 10 + 10 + 8); per node the grid,
#: row bounds and buffers.
TREE_NODE_BYTES = 45
NODE_BYTES = 112


def planner_bytes(n: int, d: int, k: int, trees: int) -> int:
    """Upper bound on the planner's arrays [bytes].

    Args:
        n: graph nodes (samples, start and goal).
        d: dimension of the space.
        k: neighbours per node (k nearest, or the expected count in the ball).
        trees: 2 for Bi-FMT*, 1 for FMT*.

    Returns:
        Bytes, including the sampling's first batch of ``n`` points.
    """
    per_node = NODE_BYTES + trees * TREE_NODE_BYTES + 3 * 8 * d
    return n * (k * SLOT_BYTES + per_node)


def available_bytes() -> int | None:
    """Memory the planner may use [bytes], the smaller of free and allowed memory.

    Free: Linux's ``MemAvailable``, else free pages. Allowed:
    :func:`address_space_room` (``ulimit -v`` / ``-d``).

    Returns:
        ``None`` when the platform says nothing.
    """
    free = _free_bytes()
    room = address_space_room()
    if free is None or room is None:
        return room if free is None else free
    return min(free, room)


def _free_bytes() -> int | None:
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        return None


#: Process limits and the ``/proc/self/status`` line of what each one counts.
_LIMITS = (("RLIMIT_AS", "VmSize:"), ("RLIMIT_DATA", "VmData:"))


def address_space_room() -> int | None:
    """What the process's address-space and data limits leave to allocate [bytes].

    ``ulimit -v`` (``RLIMIT_AS``) caps the whole address space, ``ulimit -d``
    (``RLIMIT_DATA``) the data segment; past either, allocation fails however
    much memory the machine has free.

    Returns:
        The smaller room left under the limits set, or ``None`` when none is
        (or the platform has no ``resource`` module).
    """
    try:
        import resource
    except ImportError:  # not on POSIX
        return None
    used = _status()
    rooms = []
    for name, field in _LIMITS:
        limit = getattr(resource, name, None)
        if limit is None:
            continue
        soft, _ = resource.getrlimit(limit)
        if soft != resource.RLIM_INFINITY:
            rooms.append(max(0, soft - used.get(field, 0)))
    return min(rooms) if rooms else None


def _status() -> dict[str, int]:
    """``VmSize`` and ``VmData`` of this process [bytes] (empty off Linux)."""
    out: dict[str, int] = {}
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith(("VmSize:", "VmData:")):
                    key, value = line.split()[:2]
                    out[key] = int(value) * 1024
    except OSError:
        pass
    return out


#: Estimates up to this are accepted without asking the machine [bytes]: reading its
#: free memory (``/proc/meminfo``) is a large part of a small plan's fixed overhead,
#: and a process that has loaded numpy, scipy and numba already uses more.
ALWAYS_FITS = 64 * 2**20


def check_memory(samples: int, d: int, k_of_n: Callable[[int], int], trees: int) -> None:
    """Refuse a sample count whose arrays would not fit in the available memory.

    Args:
        samples: valid samples N asked for.
        d: dimension.
        k_of_n: ``n -> k``, neighbours per node for ``n`` nodes.
        trees: 2 for Bi-FMT*, 1 for FMT*.

    Raises:
        InvalidInputError: the estimate exceeds the available memory; the
            message gives both and the largest N that fits. An estimate up
            to :data:`ALWAYS_FITS` is accepted without asking the machine.
    """

    def need(m: int) -> int:
        return planner_bytes(m + 2, d, k_of_n(m + 2), trees)

    if need(samples) <= ALWAYS_FITS:
        return
    avail = available_bytes()
    if avail is None or need(samples) <= avail:
        return
    lo, hi = 2, samples  # need(lo) fits unless the machine is out of memory altogether
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if need(mid) <= avail else (lo, mid)
    gib = 2.0**30
    limited = address_space_room() == avail
    where = " under this process's memory limit (ulimit -v / -d)" if limited else ""
    more = "a higher limit" if limited else "a machine with more memory"
    raise InvalidInputError(
        f"samples = {samples} needs about {need(samples) / gib:.1f} GiB for the planner's "
        f"graph in {d}-D, but {avail / gib:.1f} GiB are available{where}; the largest sample "
        f"count that fits is about {lo} (fewer samples, or {more})"
    )
