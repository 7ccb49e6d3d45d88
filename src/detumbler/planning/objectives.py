"""Path objectives: joint-space length, the paper's tr(J J^T), platform disturbance.

Objectives are batch-first: :meth:`Objective.edge_costs` prices many straight
segments in one call; the planners price every graph edge once, up front.
All objectives are additive over segments and symmetric (a segment costs the
same in both directions), which the bidirectional planner relies on.
:data:`OBJECTIVES` names them for the command line and the benchmarks.
"""

from __future__ import annotations

import abc
import functools
import math
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_states
from detumbler.errors import InvalidInputError
from detumbler.params import RobotParameters
from detumbler.planning.objective_names import DEFAULT_DISTURBANCE_WEIGHT
from detumbler.protocol import HasFloatingModel, HasFullConfigurations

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


def eq10_jacobians(Q6: NDArray[np.float64]) -> NDArray[np.float64]:
    """Brush-tip Jacobians with all nine columns of eq. (10), batched.

    :meth:`detumbler.model.dh.DHChain.eq10_jacobians` of the paper's chain:
    :func:`paper_jacobians`' six revolute columns and the translational
    columns of rows 0, 7 and 8 (d0, d7, a8), unit vectors that add 3 to
    tr(J J^T) everywhere.

    Args:
        Q6: ``(n, 6)`` joint angles [rad].

    Returns:
        ``(n, 6, 9)`` array, column ``i`` for DH row ``i``.

    Raises:
        InvalidInputError: ``Q6`` is not an ``(n, 6)`` array.
    """
    from detumbler.model.dh import DHChain

    return DHChain.paper().eq10_jacobians(as_states("Q6", Q6, 6))


JACOBIAN_COLUMNS: dict[str, Jacobian] = {"arm": paper_jacobians, "eq10": eq10_jacobians}
""":class:`JacobianTrace`'s ``columns``: the six revolute joints (``"arm"``, the
default) or the nine rows of eq. (10) (``"eq10"``, the paper's variant)."""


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
        """Costs of the segments ``A[i] -> B[i]``.

        Args:
            A: ``(m, d)`` segment starts [rad].
            B: ``(m, d)`` segment ends [rad].

        Returns:
            ``(m,)`` array.

        Raises:
            InvalidInputError: ``A`` or ``B`` is not an ``(m, d)`` array, or
                their shapes differ.
        """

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
        """Segment lengths ``|B[i] - A[i]|`` [rad]; shapes as the base's."""
        Am, Bm = _segments(A, B)
        return np.linalg.norm(Bm - Am, axis=1)

    def __repr__(self) -> str:
        return "PathLength()"


class _Quadrature(AdditiveObjective):
    """An objective integrated along each segment by Gauss-Legendre quadrature."""

    nodes: int

    def _set_nodes(self, nodes: int) -> None:
        if int(nodes) < 1:
            raise InvalidInputError(f"nodes must be >= 1, got {nodes!r}")
        self.nodes = int(nodes)
        x, wts = np.polynomial.legendre.leggauss(self.nodes)
        self._s = 0.5 * (x + 1.0)
        self._w = 0.5 * wts

    def _nodes_along(self, A: NDArray[np.float64], D: NDArray[np.float64]) -> NDArray[np.float64]:
        """The ``(m * nodes, d)`` quadrature points of the segments ``A[i] -> A[i] + D[i]``."""
        P = A[:, None, :] + self._s[None, :, None] * D[:, None, :]
        return P.reshape(A.shape[0] * self.nodes, A.shape[1])


class JacobianTrace(_Quadrature):
    """The paper's cost J = tr(J J^T) (section 3.2), integrated along the path.

    A segment ``a -> b`` costs ``integral_0^L tr(J(q(s)) J(q(s))^T) ds`` with
    ``q(s) = a + s (b - a) / L`` and ``L = |b - a|`` the joint-space length
    [rad]; the integral is computed by ``nodes``-point Gauss-Legendre
    quadrature (exact for polynomials of degree ``2 nodes - 1`` in ``s``).
    tr(J J^T) is the squared Frobenius norm of the brush-tip Jacobian
    (eq. 10); it is the same in the paper's mirrored DH convention and the
    standard one. ``columns`` picks that Jacobian's columns: the six revolute
    joints (``"arm"``) or all nine rows eq. (10) sums over (``"eq10"``: the
    translational d0, d7 and a8 too). Each of those three is a unit column,
    so ``"eq10"`` prices a segment ``3 L`` more: a length penalty, which moves
    the optimum towards shorter paths.

    Attributes:
        nodes: quadrature points per segment.
        columns: ``"arm"`` or ``"eq10"`` (:data:`JACOBIAN_COLUMNS`).
    """

    def __init__(
        self,
        jacobian: Jacobian | None = None,
        *,
        batch_jacobian: Jacobian | None = None,
        lift: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
        nodes: int = 3,
        columns: str = "arm",
    ) -> None:
        """Build the objective from a Jacobian.

        Args:
            jacobian: ``q6 (6,) -> (6, 6)`` Jacobian, called once per point.
            batch_jacobian: ``(n, 6) -> (n, 6, 6)``; faster. With neither,
                the paper's chain (:func:`paper_jacobians`).
            lift: maps planning states ``(n, d)`` to joint vectors ``(n, 6)``,
                e.g. ``DeploymentProblem.to_full``; identity when omitted.
            nodes: Gauss-Legendre points per segment, >= 1.
            columns: the paper's chain's columns: ``"arm"`` (six revolute
                joints) or ``"eq10"`` (all nine rows of eq. 10); only
                without a Jacobian of one's own.

        Raises:
            InvalidInputError: both Jacobians given, ``nodes < 1``, unknown
                ``columns`` or ``"eq10"`` with a Jacobian of one's own.
        """
        if jacobian is not None and batch_jacobian is not None:
            raise InvalidInputError("give at most one of jacobian= or batch_jacobian=")
        if columns not in JACOBIAN_COLUMNS:
            raise InvalidInputError(
                f"columns must be one of {', '.join(JACOBIAN_COLUMNS)}, got {columns!r}"
            )
        if columns != "arm" and (jacobian is not None or batch_jacobian is not None):
            raise InvalidInputError(
                f"columns={columns!r} selects the paper chain's Jacobian; a jacobian= or "
                "batch_jacobian= of one's own has its own columns"
            )
        if jacobian is None and batch_jacobian is None:
            batch_jacobian = JACOBIAN_COLUMNS[columns]
        self.columns = columns
        self._width = 9 if columns == "eq10" else 6
        self._set_nodes(nodes)
        self._jacobian = jacobian
        self._batch = batch_jacobian
        self._lift = lift

    @classmethod
    def for_problem(cls, problem: object, **kwargs: object) -> JacobianTrace:
        """The paper's objective on a problem's states, lifted by its ``to_full`` if any."""
        lift = problem.to_full if isinstance(problem, HasFullConfigurations) else None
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
        w = self._width
        if J.shape != (n, 6, w):
            raise InvalidInputError(
                f"the Jacobian must be (6, {w}) per state, ({n}, 6, {w}) in all, "
                f"got shape {J.shape}"
            )
        return np.einsum("nij,nij->n", J, J)

    def edge_costs(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """Integral of tr(J J^T) over each segment [rad].

        Shapes and errors: :meth:`AdditiveObjective.edge_costs` (and :meth:`trace`).
        """
        A, B = _segments(A, B)
        D = B - A
        tr = self.trace(self._nodes_along(A, D)).reshape(A.shape[0], self.nodes)
        return np.linalg.norm(D, axis=1) * (tr @ self._w)

    def __repr__(self) -> str:
        if self.columns == "arm":
            return f"JacobianTrace(nodes={self.nodes})"
        return f"JacobianTrace(nodes={self.nodes}, columns={self.columns!r})"


class PlatformDisturbance(_Quadrature):
    """Platform rotation travelled along the path [rad], optionally added to its length.

    Beyond the paper: on a free-floating platform at zero momentum the
    platform turns at ``omega_b = J_omega(q) qd`` (the angular rows of the
    generalized Jacobian, :mod:`detumbler.dynamics.generalized_jacobian`). A
    segment ``a -> b`` of joint-space length ``L`` has disturbance
    ``D = integral_0^L |J_omega(q(s)) u| ds = integral_0^1 |J_omega(q(t)) (b - a)| dt``
    (``u`` the unit direction), the total angle the platform turns through,
    by ``nodes``-point Gauss-Legendre quadrature. It depends on the path's
    geometry only, not its timing. The segment costs ``D`` when ``weight`` is
    ``inf`` and ``L + weight * D`` otherwise.

    ``D`` bounds the final attitude change from above (rotations along a path
    partly cancel), so this objective prices the work the attitude control
    does, not only where the platform ends up.

    Attributes:
        weight: the disturbance's weight ``w`` [1] (``inf``: disturbance only).
        nodes: quadrature points per segment.
        cost_per_length: lower bound on cost per unit of Euclidean length: 1
            with a finite weight (``D >= 0``), 0 for disturbance only (no
            straight-line heuristic bounds it from below but 0).
    """

    def __init__(
        self,
        weight: float = math.inf,
        *,
        batch_jacobian: Jacobian | None = None,
        lift: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
        nodes: int = 3,
        params: RobotParameters | None = None,
    ) -> None:
        """Build the objective.

        Args:
            weight: ``w >= 0`` in ``L + w D``, or ``inf`` for ``D`` alone.
            batch_jacobian: ``(n, j) -> (n, 6, j)`` generalized Jacobians
                (rows ``[v; omega]``) of the joints the lift gives; default:
                detumbler's arm, hand-derived
                (:func:`detumbler.dynamics.generalized_jacobian.paper_base_jacobians`).
                For another free-flyer robot use
                :func:`~detumbler.dynamics.generalized_jacobian.pinocchio_base_jacobians`.
            lift: maps planning states ``(n, d)`` to joint vectors ``(n, j)``,
                affine (e.g. ``DeploymentProblem.to_full``); identity when omitted.
            nodes: Gauss-Legendre points per segment, >= 1.
            params: the default Jacobian's robot parameters (platform
                inertia, panel placement; default: the paper's); only
                without ``batch_jacobian``.

        Raises:
            InvalidInputError: a negative or NaN weight, ``nodes < 1``, or
                ``params`` with a ``batch_jacobian``.
        """
        w = float(weight)
        if not w >= 0.0:
            raise InvalidInputError(
                f"weight must be >= 0 (or inf: disturbance only), got {weight!r}"
            )
        self._set_nodes(nodes)
        self.weight = w
        self.cost_per_length = 0.0 if math.isinf(w) else 1.0
        if params is not None and batch_jacobian is not None:
            raise InvalidInputError("give params= or batch_jacobian=, not both")
        if batch_jacobian is None:
            from detumbler.dynamics.generalized_jacobian import paper_base_jacobians

            batch_jacobian = (
                paper_base_jacobians
                if params is None
                else functools.partial(paper_base_jacobians, params=params)
            )
        self._batch = batch_jacobian
        self._lift = lift

    @classmethod
    def for_problem(cls, problem: object, **kwargs: Any) -> PlatformDisturbance:
        """The objective on a problem's states, lifted by its ``to_full`` if any.

        A problem with a ``floating_model()`` (a
        :class:`~detumbler.planning.robot_problem.RobotProblem`: any URDF put on
        a free-flyer root) gets that robot's generalized Jacobian
        (:func:`~detumbler.dynamics.generalized_jacobian.pinocchio_base_jacobians`);
        other problems, detumbler's arm.
        """
        if isinstance(problem, HasFloatingModel) and "batch_jacobian" not in kwargs:
            from detumbler.dynamics.generalized_jacobian import pinocchio_base_jacobians

            kwargs["batch_jacobian"] = pinocchio_base_jacobians(problem.floating_model())
        lift = problem.to_full if isinstance(problem, HasFullConfigurations) else None
        return cls(lift=lift, **kwargs)

    def _joints(self, Q: NDArray[np.float64]) -> NDArray[np.float64]:
        if self._lift is None:
            return Q
        out = np.asarray(self._lift(Q), dtype=float)
        if out.ndim != 2 or out.shape[0] != Q.shape[0]:
            raise InvalidInputError(
                f"lift must map ({Q.shape[0]}, d) to ({Q.shape[0]}, j), got shape {out.shape}"
            )
        return out

    def platform_rates(self, Q: ArrayLike, V: ArrayLike) -> NDArray[np.float64]:
        """Platform angular velocities ``J_omega(q) qd`` at states with rates.

        Args:
            Q: ``(n, d)`` planning states [rad].
            V: ``(n, d)`` their rates [rad/s] (or directions [rad]).

        Returns:
            ``(n, 3)`` array [rad/s], in the platform frame.
        """
        Qm, Vm = _segments(Q, V)
        Q6 = self._joints(Qm)
        # The lift is affine, so a direction maps through its linear part.
        V6 = self._joints(Qm + Vm) - Q6
        J = np.asarray(self._batch(Q6), dtype=float)
        if J.shape != (Q6.shape[0], 6, Q6.shape[1]):
            raise InvalidInputError(
                f"the generalized Jacobian must be (6, {Q6.shape[1]}) per state, got {J.shape}"
            )
        return np.einsum("nij,nj->ni", J[:, 3:], V6)

    def disturbance(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """Platform rotation travelled along each segment, ``D`` [rad], ``(m,)`` array."""
        A, B = _segments(A, B)
        D = B - A
        Dk = np.repeat(D, self.nodes, axis=0)
        rates = np.linalg.norm(self.platform_rates(self._nodes_along(A, D), Dk), axis=1)
        rates = rates.reshape(A.shape[0], self.nodes)
        return rates @ self._w

    def edge_costs(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
        """``D`` (weight ``inf``) or ``L + weight * D`` per segment [rad], as the base's."""
        A, B = _segments(A, B)
        out = np.empty(A.shape[0])
        # Chunks keep the quadrature's work arrays small on big graphs.
        step = max(1, 20000 // self.nodes)
        for i in range(0, A.shape[0], step):
            out[i : i + step] = self.disturbance(A[i : i + step], B[i : i + step])
        if math.isinf(self.weight):
            return out
        return np.linalg.norm(B - A, axis=1) + self.weight * out

    def __repr__(self) -> str:
        return f"PlatformDisturbance(weight={self.weight:g}, nodes={self.nodes})"


ObjectiveFactory = Callable[..., AdditiveObjective]
"""Builds an objective for a planning problem: ``factory(problem, **options)``."""

OBJECTIVES: dict[str, ObjectiveFactory] = {
    "length": lambda problem=None, **options: PathLength(**options),
    "jacobian-trace": lambda problem=None, **options: JacobianTrace.for_problem(problem, **options),
    "jacobian-trace-eq10": lambda problem=None, **options: JacobianTrace.for_problem(
        problem, **{"columns": "eq10", **options}
    ),
    "platform-disturbance": lambda problem=None, **options: PlatformDisturbance.for_problem(
        problem, **{"weight": DEFAULT_DISTURBANCE_WEIGHT, **options}
    ),
}
"""Objectives by name, each a factory ``factory(problem, **options)``.

``"length"``: joint-space path length (:class:`PathLength`); ``"jacobian-trace"``:
the paper's J = tr(J J^T) of the six revolute columns (:class:`JacobianTrace`,
lifted by the problem's ``to_full``); ``"jacobian-trace-eq10"``: the same with
all nine columns of eq. (10) (``columns="eq10"``, the paper variant's);
``"platform-disturbance"``: :class:`PlatformDisturbance` (option
``weight``). The CLI (``detumbler plan --objective``) and
:class:`~detumbler.planning.options.BiFMTOptions` read their choices from this
dict (:data:`~detumbler.planning.objective_names.OBJECTIVE_NAMES` keeps the
names importable without numpy; a test keeps the two in step).
"""


def make_objective(objective: Objective | str, problem: object = None, **options: Any) -> Objective:
    """``objective`` itself, or the registered objective of that name built for ``problem``.

    Args:
        objective: an objective, or a key of :data:`OBJECTIVES`.
        problem: the planning problem whose states the objective prices.
        options: keywords of the named objective (e.g. ``weight``); only with a name.

    Raises:
        InvalidInputError: unknown name (the message lists the valid ones), bad
            options, or options given with an objective object.
    """
    if not isinstance(objective, str):
        if options:
            raise InvalidInputError(
                f"objective options {sorted(options)} apply to a named objective only, "
                f"got the object {objective!r}"
            )
        return objective
    if objective not in OBJECTIVES:
        raise InvalidInputError(
            f"objective must be one of the registered objectives, got {objective!r}; "
            f"valid: {', '.join(OBJECTIVES)}"
        )
    try:
        return OBJECTIVES[objective](problem, **options)
    except TypeError as exc:
        raise InvalidInputError(
            f"objective {objective!r}: bad options {sorted(options)}: {exc}"
        ) from exc
