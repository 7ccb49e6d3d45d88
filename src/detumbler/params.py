"""Physical parameters of the detumbling robot (paper table 4, DESIGN.md) and the paper's poses.

Everything the URDF generator and the hand-derived model need besides the DH
table lives in :class:`RobotParameters`. Units: [m], [kg], [kg m^2]. The
paper's locked wrist (eq. 26), its query (section 4.2) and :func:`lock_wrist`
are defined here once for the model, the planner, the viewer and the CLI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.errors import InvalidInputError


@dataclass(frozen=True)
class RobotParameters:
    """Masses, inertias and geometry of platform, panels and arm.

    Attributes:
        platform_mass: central body mass [kg].
        platform_inertia: principal moments about its CM [kg m^2].
        platform_size: edge of the cubic central body [m].
        panel_mass: mass of one solar panel [kg].
        panel_inertia: principal moments of one panel about its centre [kg m^2].
        panel_size: panel extents along platform x, y, z [m].
        panel_offset: panel centres at ``(0, +-panel_offset, 0)`` [m]. The
            paper gives no placement; 1.8 m puts each panel's inner edge on
            the platform's face. With the panels' parallel axis term it sets
            the platform's inertia
            (:func:`detumbler.dynamics.lagrangian_floating.platform_inertia`:
            diag(569.6, 402, 569.6) kg m^2 here) and so every
            attitude figure.
        body_mass: mass of each arm body i = 1..6, at the origin of DH frame i [kg].
        body_inertia: isotropic rotational inertia of each arm body [kg m^2].
        joint_radius: radius of the joint housing cylinders [m].
        joint_length: length of the joint housing cylinders [m].
        link_radius: radius of the L1 / L2 tubes (collision and visual) [m].
        brush_radius: radius of the brush tube [m].
    """

    platform_mass: float = 1000.0
    platform_inertia: tuple[float, float, float] = (400.0, 400.0, 400.0)
    platform_size: float = 1.6
    panel_mass: float = 20.0
    panel_inertia: tuple[float, float, float] = (20.0, 1.0, 20.0)
    panel_size: tuple[float, float, float] = (1.6, 2.0, 0.015)
    panel_offset: float = 1.8
    body_mass: float = 10.0
    body_inertia: float = 1.0
    joint_radius: float = 0.15
    joint_length: float = 0.3
    link_radius: float = 0.05
    brush_radius: float = 0.04

    def __post_init__(self) -> None:
        for name in (
            "platform_mass",
            "platform_size",
            "panel_mass",
            "body_mass",
            "body_inertia",
            "joint_radius",
            "joint_length",
            "link_radius",
            "brush_radius",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidInputError(f"{name} must be a finite number > 0, got {value!r}")
        for name in ("platform_inertia", "panel_inertia", "panel_size"):
            value = getattr(self, name)
            if not (
                isinstance(value, tuple)
                and len(value) == 3
                and all(isinstance(x, int | float) and math.isfinite(x) and x > 0 for x in value)
            ):
                raise InvalidInputError(
                    f"{name} must be a tuple of 3 finite numbers > 0, got {value!r}"
                )
        for name in ("platform_inertia", "panel_inertia"):
            a, b, c = sorted(getattr(self, name))
            if c > a + b:
                raise InvalidInputError(
                    f"{name} must be principal moments of a body (each at most the sum of "
                    f"the other two), got {getattr(self, name)!r}"
                )
        inner = 0.5 * (self.platform_size + self.panel_size[1])
        offset = self.panel_offset
        if not (isinstance(offset, int | float) and math.isfinite(offset) and offset >= inner):
            raise InvalidInputError(
                f"panel_offset must be a finite number >= {inner:g} m (half the platform's "
                f"size plus half a panel's length along y: the panels outside the platform), "
                f"got {offset!r}"
            )

    def with_platform(
        self, *, inertia_scale: float = 1.0, panel_offset: float | None = None
    ) -> RobotParameters:
        """These parameters with the platform's inertia scaled and the panels moved.

        Args:
            inertia_scale: factor on :attr:`platform_inertia` (the central
                body's moments; the panels' own and their offset terms are
                separate), finite and > 0.
            panel_offset: new :attr:`panel_offset` [m]; ``None`` keeps it.

        Returns:
            A new :class:`RobotParameters`.

        Raises:
            InvalidInputError: a scale that is not a finite number > 0, or an
                offset that puts the panels into the platform.
        """
        scale = inertia_scale
        if not (isinstance(scale, int | float) and math.isfinite(scale) and scale > 0):
            raise InvalidInputError(f"inertia_scale must be a finite number > 0, got {scale!r}")
        inertia = tuple(float(scale) * x for x in self.platform_inertia)
        offset = self.panel_offset if panel_offset is None else panel_offset
        return replace(self, platform_inertia=inertia, panel_offset=offset)  # type: ignore[arg-type]


PAPER = RobotParameters()
"""The paper's robot."""


LOCKED_WRIST: tuple[float, float, float] = (0.0, math.pi / 2, 0.0)
"""Wrist angles (q4, q5, q6) [rad] while planning in (q1, q2, q3), eq. (26)."""

PAPER_START: tuple[float, float, float] = (math.pi / 4, 0.0, math.pi)
"""The paper's start (q1, q2, q3) [rad], section 4.2: the arm folded flat over the
deck. It lies on the boundaries q2 = 0 and q2 + q3 = pi of eqs. (27)-(29)."""

PAPER_GOAL: tuple[float, float, float] = (0.0, math.pi / 2, 0.0)
"""The paper's goal (q1, q2, q3) [rad], section 4.2."""


def lock_wrist(Q: ArrayLike) -> NDArray[np.float64]:
    """Append the locked wrist (q4, q5, q6) = (0, pi/2, 0) to subspace states, eq. (26).

    Args:
        Q: ``(n, 3)`` array of (q1, q2, q3) [rad], or one ``(3,)`` state.

    Returns:
        ``(n, 6)`` joint angles [rad] (``(6,)`` for a ``(3,)`` input).

    Raises:
        InvalidInputError: ``Q`` does not have 3 columns.
    """
    A = np.asarray(Q, dtype=float)
    if A.shape[-1:] != (3,) or A.ndim > 2:
        raise InvalidInputError(
            f"lock_wrist needs (n, 3) or (3,) states (q1, q2, q3), got shape {A.shape}"
        )
    wrist = np.broadcast_to(np.asarray(LOCKED_WRIST), (*A.shape[:-1], 3))
    return np.concatenate([A, wrist], axis=-1)


STOWED: tuple[float, ...] = tuple(float(x) for x in lock_wrist(PAPER_START))
"""The six joint angles of the paper's start [rad]: the SRDF's ``stowed`` state."""


#: The paper's joint speed bound [rad/s], eq. (25): 0.5 deg/s (section 4.2).
PAPER_OMEGA_MAX = math.radians(0.5)
#: The paper's joint acceleration bound [rad/s^2], eq. (25): 5 deg/s^2.
PAPER_DOMEGA_MAX = math.radians(5.0)
