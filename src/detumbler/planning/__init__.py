"""Planning: the deployment problem (eqs. 26-29), Bi-FMT* (table 3) and trajectories (eqs. 21-25).

Modules: :mod:`~detumbler.planning.problem` (start, goal, bounds),
:mod:`~detumbler.planning.validity` (analytic eqs. 27-29, coal collision, custom),
:mod:`~detumbler.planning.sampling` (Halton samples),
:mod:`~detumbler.planning.objectives` (path length, tr(J J^T)),
:mod:`~detumbler.planning.bifmt` (Bi-FMT* and FMT*, compiled kernels beside it),
:mod:`~detumbler.planning.trajectory` (timing within the joint limits).
"""
