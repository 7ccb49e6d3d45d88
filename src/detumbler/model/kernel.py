"""Batch collision kernel for robots made of primitives, in numba.

:class:`CollisionKernel` reads, once, a Pinocchio model of revolute joints and
a ``pin.GeometryModel`` whose checked objects are spheres, capsules,
cylinders or boxes: its active collision pairs, every object's shape, parent
joint and placement. It then classifies whole arrays of configurations in one
numba call (:mod:`detumbler.model.classify`): batched forward kinematics
(:mod:`detumbler.model.placements`: ``oMi = oMparent * jointPlacement *
exp(axis q)`` per joint, ``oMg = oMi * placement`` per object) and the pair
tests of :mod:`detumbler.model.primitives` (a bounding-sphere and a
world-axis box test per pair first, both directions of the free proof),
stopping at a state's first proven collision. Motions are classified in one
call too (:meth:`CollisionKernel.classify_segments`, on the
:class:`~detumbler.model.segments.Segments` a problem checked): the states
are interpolated in numba and a segment stops at its first colliding state.
The three entries, :meth:`~CollisionKernel.classify_states`,
:meth:`~CollisionKernel.classify_state` and
:meth:`~CollisionKernel.classify_segments`, take their arguments as the
problem checked them.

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

from detumbler.errors import InvalidInputError, ModelError
from detumbler.model import classify, placements
from detumbler.model.kernel_arrays import Joints, KernelModel, Mounts, PackedKernel, Shapes, pack
from detumbler.model.primitives import BOX, CAPSULE, CONTACT_GAP, CYLINDER, SPHERE
from detumbler.model.segments import Segments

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
        model: the :class:`~detumbler.model.kernel_arrays.KernelModel` read
            (its ``pairs`` in checking order).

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
        axes = [(0.0, 0.0, 0.0)] + [_joint_axis(model.joints[j]) for j in range(1, nj)]
        objects = geometry_model.geometryObjects
        shapes = [_shape(g.geometry) or (SPHERE, (0.0, 0.0, 0.0)) for g in objects]
        placements = [model.jointPlacements[j] for j in range(nj)]
        joints = Joints(
            parent=np.array([model.parents[j] for j in range(nj)], dtype=np.int64),
            idx_q=np.array([model.joints[j].idx_q for j in range(nj)], dtype=np.int64),
            jR=np.stack([np.asarray(m.rotation) for m in placements]),
            jp=np.stack([np.asarray(m.translation) for m in placements]),
            axis=np.array(axes, dtype=float),
        )
        kinds = Shapes(
            kind=np.array([k for k, _ in shapes], dtype=np.int64),
            dims=np.array([d for _, d in shapes], dtype=float),
            bound=np.array([_bound(k, d) for k, d in shapes], dtype=float),
        )
        mounts = Mounts(
            gjoint=np.array([g.parentJoint for g in objects], dtype=np.int64),
            gR=np.stack([np.asarray(g.placement.rotation) for g in objects]),
            gp=np.stack([np.asarray(g.placement.translation) for g in objects]),
        )
        pair_array = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        self.model = KernelModel(joints, kinds, mounts, pair_array, float(tolerance), float(margin))
        self._packed: PackedKernel = pack(self.model)
        self._order_pairs()
        self._compile()

    def _compile(self) -> None:
        """Compile (or load from numba's cache) the segment and one-state entries now.

        :meth:`_order_pairs` has compiled the batch entry; without this the
        other two would compile inside a plan's time limit on a fresh machine.
        """
        q = np.zeros((1, self.nq))
        one = Segments(q, q, np.ones(1, dtype=np.int64))
        self.classify_segments(one, q[0] - 1.0, q[0] + 1.0)
        self.classify_state(q[0])

    def _order_pairs(self, samples: int = 2000) -> None:
        """Order the pairs by how often they collide on seeded random states.

        A state stops at its first colliding pair, so the frequent ones go
        first; the order changes the cost, never the answer.
        """
        pairs = self.model.pairs
        if pairs.shape[0] < 2:
            return
        rng = np.random.default_rng(0)
        Q = rng.uniform(-np.pi, np.pi, (samples, self.nq))
        hits = np.zeros(pairs.shape[0])
        for k in range(pairs.shape[0]):
            codes = np.empty(samples, dtype=np.int8)
            alone = pack(self.model._replace(pairs=pairs[k : k + 1]))
            classify.classify_batch(Q, *alone, codes)
            hits[k] = np.count_nonzero(codes == COLLIDING)
        self.model = self.model._replace(pairs=pairs[np.argsort(-hits, kind="stable")])
        self._packed = pack(self.model)

    def classify_states(self, Q: NDArray[np.float64]) -> NDArray[np.int8]:
        """Classify configurations.

        Args:
            Q: ``(n, nq)`` finite C-contiguous float array of joint angles
                [rad], as the problem checked it.

        Returns:
            ``(n,)`` int8 array of :data:`FREE`, :data:`COLLIDING`, :data:`UNCERTAIN`.
        """
        out = np.empty(Q.shape[0], dtype=np.int8)
        classify.classify_batch(Q, *self._packed, out)
        return out

    def classify_state(self, q: Any) -> int:
        """Classify one configuration ``q``: ``nq`` finite real numbers [rad].

        The scalar entry for per-state callers: only the length is checked,
        the numbers are taken as floats.

        Raises:
            InvalidInputError: ``q`` does not hold ``nq`` numbers.
        """
        # Floats each, so that numba sees one tuple type whatever the numbers.
        t = tuple(map(float, q))
        if len(t) != self.nq:  # numba reads tuples unchecked
            raise InvalidInputError(f"q must hold {self.nq} angles, got {len(t)}")
        return int(classify.classify_state(t, *self._packed))

    def classify_segments(
        self,
        segments: Segments,
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
    ) -> tuple[NDArray[np.int8], int]:
        """Classify straight segments by their interpolated states.

        A state outside ``[lower, upper]`` counts as colliding. The segment
        stops at its first colliding state, visiting its states in
        :func:`~detumbler.model.segments.visiting_order`.

        Args:
            segments: ``(m, nq)`` finite segments, as the problem checked them.
            lower: ``(nq,)`` C-contiguous lowest valid angles [rad].
            upper: ``(nq,)`` C-contiguous highest valid angles [rad].

        Returns:
            ``(m,)`` int8 array: :data:`FREE` (every state proven free),
            :data:`COLLIDING` (one state out of bounds or proven colliding)
            or :data:`UNCERTAIN` (neither); and the number of states
            classified.
        """
        s = segments
        out = np.empty(len(s), dtype=np.int8)
        checked = classify.classify_segments(
            s.A, s.B, s.counts, s.first, s.exact_end, lower, upper, *self._packed, out
        )
        return out, int(checked)

    def placements(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World placements of every geometry object at ``q`` (for tests).

        Returns:
            ``(ng, 3, 3)`` rotations and ``(ng, 3)`` translations [m].
        """
        return placements.place_state(np.asarray(q, dtype=float), *self._packed)
