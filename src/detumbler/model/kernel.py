"""Batch collision kernel for robots made of primitives, in numba.

:class:`CollisionKernel` reads, once, a Pinocchio model of revolute joints and
a ``pin.GeometryModel`` whose checked objects are spheres, capsules,
cylinders or boxes: its active collision pairs, every object's shape, parent
joint and placement. It then classifies whole arrays of configurations in one
numba call: batched forward kinematics (``oMi = oMparent * jointPlacement *
exp(axis q)`` per joint, ``oMg = oMi * placement`` per object) and the pair
tests of :mod:`detumbler.model.primitives` (a bounding-sphere and a
world-axis box test per pair first, both directions of the free proof),
stopping at a state's first proven collision. Motions are classified in one
call too (:meth:`CollisionKernel.classify_segments`): the states are
interpolated in numba and a segment stops at its first colliding state.

Each state comes back :data:`FREE` (every pair proven to penetrate by less
than the contact tolerance), :data:`COLLIDING` (a pair proven to penetrate by
more) or :data:`UNCERTAIN` (neither, within about ``margin`` of the
tolerance); callers hand the uncertain ones to coal
(:class:`~detumbler.model.collision.CollisionChecker`). Geometry the kernel
cannot represent (meshes, scaled shapes, joints other than revolute) makes
:func:`kernel_support` say why, and the checker uses coal throughout.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from detumbler._checks import as_states
from detumbler.errors import InvalidInputError, ModelError
from detumbler.model.primitives import (
    BOX,
    CAPSULE,
    CONTACT_GAP,
    CYLINDER,
    SPHERE,
    classify_batch,
    classify_segments,
    classify_state,
    pack,
    place_state,
)

FREE = 0
COLLIDING = 1
UNCERTAIN = 2

#: Proof margin [m] on either side of the contact tolerance, for coal's own error.
DEFAULT_MARGIN = 1e-5

_AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0)}
_AXES["JointModelRZ"] = (0.0, 0.0, 1.0)


def _shape(geometry: Any) -> tuple[int, tuple[float, float, float]] | None:
    """(kind, dims) of a coal shape, or None when it is not one of ours."""
    import coal

    if isinstance(geometry, coal.Sphere):
        return SPHERE, (float(geometry.radius), 0.0, 0.0)
    if isinstance(geometry, coal.Capsule):
        return CAPSULE, (float(geometry.radius), float(geometry.halfLength), 0.0)
    if isinstance(geometry, coal.Cylinder):
        return CYLINDER, (float(geometry.radius), float(geometry.halfLength), 0.0)
    if isinstance(geometry, coal.Box):
        e = np.asarray(geometry.halfSide, dtype=float)
        return BOX, (float(e[0]), float(e[1]), float(e[2]))
    return None


def _bound(kind: int, dims: tuple[float, float, float]) -> float:
    """Radius of a ball about the centre holding the primitive [m]."""
    r, h, e = dims
    if kind == SPHERE:
        return r
    if kind == CAPSULE:
        return r + h
    return float(np.sqrt(r * r + h * h + e * e))


def _joint_axis(joint: Any) -> tuple[float, float, float] | None:
    name = joint.shortname()
    if name == "JointModelRevoluteUnaligned":
        a = np.asarray(joint.extract().axis, dtype=float)
        return float(a[0]), float(a[1]), float(a[2])
    return _AXES.get(name)


def kernel_support(
    model: Any, geometry_model: Any, pairs: list[tuple[int, int]], erosion: float = 0.0
) -> str | None:
    """Why the kernel cannot check these pairs, or ``None`` when it can.

    Args:
        model: the ``pin.Model``.
        geometry_model: the ``pin.GeometryModel``.
        pairs: geometry index pairs to check.
        erosion: how far the collision proofs erode each shape [m]; every
            radius, half-length and half-edge must exceed it.

    Returns:
        A reason naming the first unsupported joint or object, or ``None``.
    """
    for j in range(1, model.njoints):
        if _joint_axis(model.joints[j]) is None:
            return f"joint {model.names[j]!r} is a {model.joints[j].shortname()}, not revolute"
    used = sorted({i for pair in pairs for i in pair})
    for i in used:
        g = geometry_model.geometryObjects[i]
        shape = _shape(g.geometry)
        if shape is None:
            return f"geometry {g.name!r} is a {type(g.geometry).__name__}, not a primitive"
        if not np.allclose(np.asarray(g.meshScale), 1.0):
            return f"geometry {g.name!r} is scaled by {np.asarray(g.meshScale).tolist()}"
        kind, dims = shape
        smallest = min(dims[: {SPHERE: 1, CAPSULE: 1, CYLINDER: 2, BOX: 3}[kind]])
        if smallest <= erosion:
            return f"geometry {g.name!r} has a half-dimension of {smallest} m (<= {erosion} m)"
    return None


class CollisionKernel:
    """Numba collision kernel for a model's primitive geometry.

    The kernel keeps its scratch space (placements, the last joint angles)
    between calls, reusing the placements of joints whose angles did not
    change; one kernel serves one thread at a time.

    Args:
        model: ``pin.Model`` whose joints are all revolute (``nq`` angles).
        geometry_model: ``pin.GeometryModel`` of spheres, capsules, cylinders
            and boxes.
        pairs: geometry index pairs to check (the active collision pairs).
        tolerance: contact tolerance [m]: penetration up to it is no collision.
        margin: proof margin [m] (:data:`DEFAULT_MARGIN`).

    Attributes:
        nq: configuration size.
        pairs: ``(m, 2)`` int array of the checked pairs.

    Raises:
        ModelError: geometry or joints the kernel cannot represent
            (:func:`kernel_support` gives the reason).
    """

    def __init__(
        self,
        model: Any,
        geometry_model: Any,
        pairs: list[tuple[int, int]],
        tolerance: float,
        margin: float = DEFAULT_MARGIN,
    ) -> None:
        erosion = 0.5 * (float(tolerance) + float(margin) + CONTACT_GAP)
        reason = kernel_support(model, geometry_model, pairs, erosion)
        if reason is not None:
            raise ModelError(f"the collision kernel cannot check this model: {reason}")
        nj = model.njoints
        self.nq = int(model.nq)
        self._parent = np.array([model.parents[j] for j in range(nj)], dtype=np.int64)
        self._idx_q = np.array([model.joints[j].idx_q for j in range(nj)], dtype=np.int64)
        self._jR = np.stack([np.asarray(model.jointPlacements[j].rotation) for j in range(nj)])
        self._jp = np.stack([np.asarray(model.jointPlacements[j].translation) for j in range(nj)])
        axes = [(0.0, 0.0, 0.0)] + [_joint_axis(model.joints[j]) for j in range(1, nj)]
        self._axis = np.array(axes, dtype=float)
        objects = geometry_model.geometryObjects
        shapes = [_shape(g.geometry) or (SPHERE, (0.0, 0.0, 0.0)) for g in objects]
        self._kind = np.array([k for k, _ in shapes], dtype=np.int64)
        self._dims = np.array([d for _, d in shapes], dtype=float)
        self._bound = np.array([_bound(k, d) for k, d in shapes], dtype=float)
        self._gjoint = np.array([g.parentJoint for g in objects], dtype=np.int64)
        self._gR = np.stack([np.asarray(g.placement.rotation) for g in objects])
        self._gp = np.stack([np.asarray(g.placement.translation) for g in objects])
        self.pairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        self.tolerance = float(tolerance)
        self.margin = float(margin)
        self._packed = pack(*self._args())
        self._order_pairs()
        self._compile()

    def _compile(self) -> None:
        """Compile (or load from numba's cache) the segment and one-state entries now.

        :meth:`_order_pairs` has compiled the batch entry; without this the
        other two would compile inside a plan's time limit on a fresh machine.
        """
        q = np.zeros((1, self.nq))
        self.classify_segments(q, q, np.ones(1, dtype=np.int64), q[0] - 1.0, q[0] + 1.0)
        self.classify_one(q[0])

    def _order_pairs(self, samples: int = 2000) -> None:
        """Order the pairs by how often they collide on seeded random states.

        A state stops at its first colliding pair, so the frequent ones go
        first; the order changes the cost, never the answer.
        """
        if self.pairs.shape[0] < 2:
            return
        rng = np.random.default_rng(0)
        Q = rng.uniform(-np.pi, np.pi, (samples, self.nq))
        hits = np.zeros(self.pairs.shape[0])
        for k in range(self.pairs.shape[0]):
            args = list(self._args())
            args[11] = self.pairs[k : k + 1]
            codes = np.empty(samples, dtype=np.int8)
            ints, mats, vecs, scal = pack(*args)
            classify_batch(Q, ints, mats, vecs, scal, codes)
            hits[k] = np.count_nonzero(codes == COLLIDING)
        self.pairs = self.pairs[np.argsort(-hits, kind="stable")]
        self._packed = pack(*self._args())

    def _args(self) -> tuple[Any, ...]:
        return (
            self._parent,
            self._idx_q,
            self._jR,
            self._jp,
            self._axis,
            self._kind,
            self._dims,
            self._bound,
            self._gjoint,
            self._gR,
            self._gp,
            self.pairs,
            self.tolerance,
            self.margin,
        )

    def classify(self, Q: NDArray[np.float64]) -> NDArray[np.int8]:
        """Classify configurations.

        Args:
            Q: ``(n, nq)`` array of joint angles [rad].

        Returns:
            ``(n,)`` int8 array of :data:`FREE`, :data:`COLLIDING`, :data:`UNCERTAIN`.

        Raises:
            InvalidInputError: ``Q`` is not an ``(n, nq)`` array of finite numbers.
        """
        Qc = np.ascontiguousarray(as_states("Q", Q, self.nq), dtype=float)
        if not np.all(np.isfinite(Qc)):
            raise InvalidInputError("Q must be finite: the kernel has no answer for NaN or inf")
        return self.classify_unchecked(Qc)

    def classify_unchecked(self, Q: NDArray[np.float64]) -> NDArray[np.int8]:
        """:meth:`classify` of a finite C-contiguous ``(n, nq)`` float array, without checks."""
        out = np.empty(Q.shape[0], dtype=np.int8)
        ints, mats, vecs, scal = self._packed
        classify_batch(Q, ints, mats, vecs, scal, out)
        return out

    def classify_one(self, q: Any) -> int:
        """Classify one configuration ``q``: ``nq`` finite real numbers [rad].

        The scalar entry for per-state callers: only the length is checked
        (:meth:`classify` checks its input), the numbers are taken as floats.

        Raises:
            InvalidInputError: ``q`` does not hold ``nq`` numbers.
        """
        # Floats each, so that numba sees one tuple type whatever the numbers.
        t = tuple(map(float, q))
        if len(t) != self.nq:  # numba reads tuples unchecked
            raise InvalidInputError(f"q must hold {self.nq} angles, got {len(t)}")
        ints, mats, vecs, scal = self._packed
        return int(classify_state(t, ints, mats, vecs, scal))

    def classify_segments(
        self,
        A: NDArray[np.float64],
        B: NDArray[np.float64],
        counts: NDArray[np.int64],
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
        include_start: bool = True,
        exact_end: bool = False,
    ) -> tuple[NDArray[np.int8], int]:
        """Classify straight segments by their interpolated states, unchecked.

        Segment ``i``'s states are ``A[i] + (j / n) (B[i] - A[i])``, ``n =
        counts[i]``, ``j = 0 .. n`` (``j = 1 .. n`` without the start;
        ``exact_end``: ``B[i]`` at ``j = n``); a state outside ``[lower,
        upper]`` counts as colliding. The segment stops at its first
        colliding state (:func:`~detumbler.model.primitives.classify_segments`
        gives the order).

        Args:
            A: ``(m, nq)`` finite segment starts [rad], C-contiguous floats.
            B: ``(m, nq)`` finite segment ends [rad], likewise.
            counts: ``(m,)`` int64 steps per segment, each >= 1.
            lower: ``(nq,)`` lowest valid angles [rad].
            upper: ``(nq,)`` highest valid angles [rad].
            include_start: check ``j = 0`` too.
            exact_end: the end state is ``B[i]`` exactly.

        Returns:
            ``(m,)`` int8 array: :data:`FREE` (every state proven free),
            :data:`COLLIDING` (one state out of bounds or proven colliding)
            or :data:`UNCERTAIN` (neither); and the number of states
            classified.
        """
        out = np.empty(A.shape[0], dtype=np.int8)
        first = 0 if include_start else 1
        ints, mats, vecs, scal = self._packed
        checked = classify_segments(
            A, B, counts, first, exact_end, lower, upper, ints, mats, vecs, scal, out
        )
        return out, int(checked)

    def placements(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World placements of every geometry object at ``q`` (for tests).

        Returns:
            ``(ng, 3, 3)`` rotations and ``(ng, 3)`` translations [m].
        """
        ints, mats, vecs, scal = self._packed
        return place_state(np.asarray(q, dtype=float), ints, mats, vecs, scal)
