"""The collision kernel's model as named arrays, and their packing for the compiled entries.

:class:`KernelModel` names the arrays :class:`~detumbler.model.kernel.CollisionKernel`
reads from a Pinocchio model once (:class:`Joints`, the objects'
:class:`Shapes` and :class:`Mounts`, the pairs, the tolerance); :func:`pack`
lays them out, with the scratch space of the placements, in the four arrays
of :class:`PackedKernel` that the compiled entries of
:mod:`detumbler.model.classify` take (numba's dispatch costs per argument,
and the scalar entry pays it on every state).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray


class Joints(NamedTuple):
    """The ``nj`` joints: their tree, angles and placements.

    Attributes:
        parent: ``(nj,)`` parent joint of each joint.
        idx_q: ``(nj,)`` index of each joint's angle in ``q``.
        jR: ``(nj, 3, 3)`` joint placement rotations.
        jp: ``(nj, 3)`` joint placement translations [m].
        axis: ``(nj, 3)`` unit rotation axes (zero for the universe).
    """

    parent: NDArray[np.int64]
    idx_q: NDArray[np.int64]
    jR: NDArray[np.float64]
    jp: NDArray[np.float64]
    axis: NDArray[np.float64]


class Shapes(NamedTuple):
    """What each of the ``ng`` geometry objects is.

    Attributes:
        kind: ``(ng,)`` primitive kinds (``SPHERE``, ``CAPSULE``, ``CYLINDER``, ``BOX``).
        dims: ``(ng, 3)`` primitive dims [m] (:mod:`detumbler.model.primitives`).
        bound: ``(ng,)`` radii of balls about the centres holding each object [m].
    """

    kind: NDArray[np.int64]
    dims: NDArray[np.float64]
    bound: NDArray[np.float64]


class Mounts(NamedTuple):
    """Where each geometry object sits on its joint.

    Attributes:
        gjoint: ``(ng,)`` parent joint of each object.
        gR: ``(ng, 3, 3)`` object placement rotations in their joints' frames.
        gp: ``(ng, 3)`` object placement translations [m].
    """

    gjoint: NDArray[np.int64]
    gR: NDArray[np.float64]
    gp: NDArray[np.float64]


class KernelModel(NamedTuple):
    """What the kernel reads from a model, once.

    Attributes:
        joints: the :class:`Joints`.
        shapes: the objects' :class:`Shapes`.
        mounts: the objects' :class:`Mounts`.
        pairs: ``(p, 2)`` object index pairs checked, in checking order.
        tolerance: contact tolerance [m]: penetration up to it is no collision.
        margin: proof margin [m] on either side of the tolerance.
    """

    joints: Joints
    shapes: Shapes
    mounts: Mounts
    pairs: NDArray[np.int64]
    tolerance: float
    margin: float


class PackedKernel(NamedTuple):
    """A :class:`KernelModel` and the placements' scratch space in four arrays (:func:`pack`).

    Attributes:
        ints: counts, parents, angle indices, kinds, object joints, identity
            flags, the pairs' two columns, and the last colliding pair.
        mats: joint and object rotations, then the scratch world, object and
            local rotations.
        vecs: joint translations, axes, object translations and dims, then the
            scratch world and object translations and the world half-extents.
        scal: tolerance, margin, the placed flag, the bounds, then the scratch
            last angles and changed flags.
    """

    ints: NDArray[np.int64]
    mats: NDArray[np.float64]
    vecs: NDArray[np.float64]
    scal: NDArray[np.float64]


def pack(model: KernelModel) -> PackedKernel:
    """The arrays the compiled entries read and write, fresh and C-contiguous.

    ``mats`` (3 x 3 matrices), ``vecs`` (3-vectors) and ``scal`` (numbers)
    hold the model and the scratch space of the placements, so that no call
    allocates or reshapes (numba's reshape costs more than a state's
    arithmetic here); the layout is the one ``_unpack`` of
    :mod:`detumbler.model.placements` reads.
    """
    joints, shapes, mounts = model.joints, model.shapes, model.mounts
    nj, ng = joints.parent.shape[0], shapes.kind.shape[0]
    ident = np.array([np.array_equal(r, np.eye(3)) for r in mounts.gR], dtype=np.int64)
    pairs = np.asarray(model.pairs, dtype=np.int64).reshape(-1, 2)
    ints = np.concatenate(
        [
            np.array([nj, ng, pairs.shape[0]], dtype=np.int64),
            joints.parent,
            joints.idx_q,
            shapes.kind,
            mounts.gjoint,
            ident.reshape(-1),
            pairs[:, 0],
            pairs[:, 1],
            np.array([-1], dtype=np.int64),
        ]
    ).astype(np.int64)
    mats = np.zeros((3 * nj + 2 * ng, 3, 3))
    mats[:nj] = joints.jR
    mats[nj : nj + ng] = mounts.gR
    vecs = np.zeros((3 * nj + 4 * ng, 3))
    vecs[:nj] = joints.jp
    vecs[nj : 2 * nj] = joints.axis
    vecs[2 * nj : 2 * nj + ng] = mounts.gp
    vecs[2 * nj + ng : 2 * nj + 2 * ng] = shapes.dims
    scal = np.zeros(3 + ng + 2 * nj)
    scal[0], scal[1] = model.tolerance, model.margin
    scal[3 : 3 + ng] = shapes.bound
    return PackedKernel(ints, mats, vecs, scal)
