"""Dynamics: the paper's Lagrangian model (eqs. 11-19), the free-floating base, simulation.

Modules: :mod:`~detumbler.dynamics.spatial` (skew, cross),
:mod:`~detumbler.dynamics.lagrangian` (fixed base, by hand),
:mod:`~detumbler.dynamics.lagrangian_floating` (floating base, by hand),
:mod:`~detumbler.dynamics.freeflyer` (Pinocchio free-flyer helpers),
:mod:`~detumbler.dynamics.generalized_jacobian` (platform twist per joint rate),
:mod:`~detumbler.dynamics.simulation` (section 4.1 runs),
:mod:`~detumbler.dynamics.loads` (torques and platform reaction along a trajectory).
"""
