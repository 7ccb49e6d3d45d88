"""Path objectives for the planners: joint-space length and the paper's tr(J J^T).

Objectives are batch-first: :meth:`Objective.edge_costs` prices many straight
segments in one call; the planners price every graph edge once, up front.
Both objectives are additive over segments and symmetric (a segment costs the
same in both directions), which the bidirectional planner relies on.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler._checks import as_states
from detumbler.errors import InvalidInputError

Jacobian = Callable[[NDArray[np.float64]], NDArray[np.float64]]


def paper_jacobians(Q6: NDArray[np.float64]) -> NDArray[np.float64]:
    """Brush-tip Jacobians of the paper's chain (table 5, eqs. 1 and 10), batched.

    :meth:`detumbler.model.dh.DHChain.jacobians` of the paper's chain (rows
    ``[v; omega]``, joint axes ``-z`` of the frame before each joint row).

    Args:
        Q6: ``(n, 6)`` joint angles [rad].

    Returns:
        ``(n, 6, 6)`` array.

    Raises:
        InvalidInputError: ``Q6`` is not an ``(n, 6)`` array.
    """
    from detumbler.model.dh import DHChain

    return DHChain.paper().jacobians(as_states("Q6", Q6, 6))


def _segments(A: ArrayLike, B: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Segment starts and ends as two float ``(m, d)`` arrays of one shape."""
    Am = as_states("A", A)
    Bm = as_states("B", B, Am.shape[1])
    if Am.shape != Bm.shape:
        raise InvalidInputError(
            f"A and B must have equal shapes (m, {Am.shape[1]}), got {Am.shape} and {Bm.shape}"
        )
    return Am, Bm


@runtime_checkable
class Objective(Protocol):
    """An additive, symmetric path cost."""

    def edge_costs(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """Costs of the segments ``A[i] -> B[i]``, an ``(m,)`` array."""
        ...

    def path_cost(self, path: ArrayLike) -> float:
        """Cost of a ``(k, d)`` polyline: the sum of its segment costs."""
        ...


class AdditiveObjective(abc.ABC):
    """Base of additive objectives: a subclass prices segments, the path cost is their sum."""

    @abc.abstractmethod
    def edge_costs(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """Costs of the segments ``A[i] -> B[i]``, an ``(m,)`` array."""

    def path_cost(self, path: ArrayLike) -> float:
        """Cost of a polyline: the sum of its segment costs.

        Args:
            path: ``(k, d)`` waypoints [rad]; fewer than two cost 0.

        Returns:
            The cost.

        Raises:
            InvalidInputError: ``path`` is not a ``(k, d)`` array.
        """
        P = as_states("path", path)
        if P.shape[0] < 2:
            return 0.0
        return float(np.sum(self.edge_costs(P[:-1], P[1:])))


class PathLength(AdditiveObjective):
    """Euclidean length in joint space [rad], the planners' default objective.

    Attributes:
        cost_per_length: lower bound on cost per unit of Euclidean length, 1;
            planners scale their straight-line cost-to-go estimate by it.
    """

    cost_per_length: float = 1.0

    def edge_costs(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """Segment lengths ``|B[i] - A[i]|`` [rad].

        Args:
            A: ``(m, d)`` segment starts [rad].
            B: ``(m, d)`` segment ends [rad].

        Returns:
            ``(m,)`` array.

        Raises:
            InvalidInputError: ``A`` or ``B`` is not an ``(m, d)`` array, or
                their shapes differ.
        """
        Am, Bm = _segments(A, B)
        return np.linalg.norm(Bm - Am, axis=1)

    def __repr__(self) -> str:
        return "PathLength()"


class JacobianTrace(AdditiveObjective):
    """The paper's cost J = tr(J J^T) (section 3.2), integrated along the path.

    A segment ``a -> b`` costs ``integral_0^L tr(J(q(s)) J(q(s))^T) ds`` with
    ``q(s) = a + s (b - a) / L`` and ``L = |b - a|`` the joint-space length
    [rad]; the integral is computed by ``nodes``-point Gauss-Legendre
    quadrature (exact for polynomials of degree ``2 nodes - 1`` in ``s``).
    tr(J J^T) is the squared Frobenius norm of the 6 x 6 brush-tip Jacobian
    (eq. 10); it is the same in the paper's mirrored DH convention and the
    standard one.

    Attributes:
        nodes: quadrature points per segment.
    """

    def __init__(
        self,
        jacobian: Jacobian | None = None,
        *,
        batch_jacobian: Jacobian | None = None,
        lift: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
        nodes: int = 3,
    ) -> None:
        """Build the objective from a Jacobian.

        Args:
            jacobian: ``q6 (6,) -> (6, 6)`` Jacobian, called once per point.
            batch_jacobian: ``(n, 6) -> (n, 6, 6)``; faster. With neither,
                the paper's chain (:func:`paper_jacobians`).
            lift: maps planning states ``(n, d)`` to joint vectors ``(n, 6)``,
                e.g. ``DeploymentProblem.to_full``; identity when omitted.
            nodes: Gauss-Legendre points per segment, >= 1.

        Raises:
            InvalidInputError: both Jacobians given, ``nodes < 1``.
        """
        if jacobian is not None and batch_jacobian is not None:
            raise InvalidInputError("give at most one of jacobian= or batch_jacobian=")
        if jacobian is None and batch_jacobian is None:
            batch_jacobian = paper_jacobians
        if int(nodes) < 1:
            raise InvalidInputError(f"nodes must be >= 1, got {nodes!r}")
        self.nodes = int(nodes)
        self._jacobian = jacobian
        self._batch = batch_jacobian
        self._lift = lift
        x, wts = np.polynomial.legendre.leggauss(self.nodes)
        self._s = 0.5 * (x + 1.0)
        self._w = 0.5 * wts

    @classmethod
    def for_problem(cls, problem: object, **kwargs: object) -> JacobianTrace:
        """The paper's objective on a problem's states, lifted by its ``to_full`` if any."""
        lift = getattr(problem, "to_full", None)
        return cls(lift=lift, **kwargs)  # type: ignore[arg-type]

    def trace(self, Q: NDArray[np.float64]) -> NDArray[np.float64]:
        """tr(J J^T) at each state.

        Args:
            Q: ``(n, d)`` planning states [rad]; ``d = 6`` unless a ``lift``
                maps them to ``(n, 6)``.

        Returns:
            ``(n,)`` array.

        Raises:
            InvalidInputError: ``Q`` is not an ``(n, d)`` array, the lift does
                not give ``(n, 6)`` or the Jacobian not ``(6, 6)`` per state.
        """
        Q6 = as_states("Q", Q)
        n = Q6.shape[0]
        if self._lift is not None:
            Q6 = np.asarray(self._lift(Q6), dtype=float)
            if Q6.shape != (n, 6):
                raise InvalidInputError(f"lift must map ({n}, d) to ({n}, 6), got shape {Q6.shape}")
        elif Q6.shape[1] != 6:
            raise InvalidInputError(
                f"Q must be an (n, 6) array of joint angles (or give a lift), got shape {Q6.shape}"
            )
        if self._batch is not None:
            J = np.asarray(self._batch(Q6), dtype=float)
        else:
            assert self._jacobian is not None
            f = self._jacobian
            J = np.array([np.asarray(f(q), dtype=float) for q in Q6]) if n else np.zeros((0, 6, 6))
        if J.shape != (n, 6, 6):
            raise InvalidInputError(
                f"the Jacobian must be (6, 6) per state, ({n}, 6, 6) in all, got shape {J.shape}"
            )
        return np.einsum("nij,nij->n", J, J)

    def edge_costs(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """Integral of tr(J J^T) over each segment [rad].

        Args:
            A: ``(m, d)`` segment starts [rad].
            B: ``(m, d)`` segment ends [rad].

        Returns:
            ``(m,)`` array.

        Raises:
            InvalidInputError: ``A`` or ``B`` is not an ``(m, d)`` array, or
                their shapes differ (see also :meth:`trace`).
        """
        A, B = _segments(A, B)
        D = B - A
        m, k = A.shape[0], self.nodes
        P = (A[:, None, :] + self._s[None, :, None] * D[:, None, :]).reshape(m * k, A.shape[1])
        tr = self.trace(P).reshape(m, k)
        return np.linalg.norm(D, axis=1) * (tr @ self._w)

    def __repr__(self) -> str:
        return f"JacobianTrace(nodes={self.nodes})"


ObjectiveFactory = Callable[[object], Objective]
"""Builds an objective for a planning problem: ``problem -> Objective``."""

OBJECTIVES: dict[str, ObjectiveFactory] = {
    "length": lambda problem: PathLength(),
    "jacobian-trace": JacobianTrace.for_problem,
}
"""Objectives by name, each a factory ``problem -> Objective``.

``"length"``: joint-space path length (:class:`PathLength`); ``"jacobian-trace"``:
the paper's J = tr(J J^T) (:class:`JacobianTrace`, lifted by the problem's
``to_full``). The CLI (``detumbler plan --objective``) and
:class:`~detumbler.planning.options.BiFMTOptions` read their choices from this
dict; add an entry to offer another objective.
"""


def make_objective(objective: Objective | str, problem: object) -> Objective:
    """``objective`` itself, or the registered objective of that name built for ``problem``.

    Raises:
        InvalidInputError: a name not in :data:`OBJECTIVES`.
    """
    if not isinstance(objective, str):
        return objective
    factory = OBJECTIVES.get(objective)
    if factory is None:
        raise InvalidInputError(
            f"objective must be one of {', '.join(sorted(OBJECTIVES))}; got {objective!r}"
        )
    return factory(problem)
