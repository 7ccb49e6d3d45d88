"""Planning: the deployment problem (eqs. 26-29), Bi-FMT* (table 3) and trajectories (eqs. 21-25).

Modules:

- :mod:`~detumbler.planning.box_problem`: ``BoxProblem``, a box's space, query and checks.
- :mod:`~detumbler.planning.problem`: the paper's problem (start, goal, bounds, eqs. 26-29).
- :mod:`~detumbler.planning.robot_problem`: the same contract for any URDF arm.
- :mod:`~detumbler.planning.validity`: validity (analytic eqs. 27-29, coal collision, custom).
- :mod:`~detumbler.planning.metric`: metrics of non-Euclidean spaces (SO2, SO3 parts).
- :mod:`~detumbler.planning.sampling`: scrambled Halton samples of a box (table 3, step 3).
- :mod:`~detumbler.planning.objectives`: edge costs (path length, tr(J J^T), platform disturbance).
- :mod:`~detumbler.planning.objective_names`: the objectives' names, importable cheaply.
- :mod:`~detumbler.planning.options`: ``BiFMTOptions``, the planners' settings, validated.
- :mod:`~detumbler.planning.bifmt`: the planners, Bi-FMT* and FMT*.
- :mod:`~detumbler.planning.budget`: the memory a plan needs, checked before allocating.
- :mod:`~detumbler.planning._search`: the neighbour graph and the wavefront (lazy FMT* in windows).
- :mod:`~detumbler.planning._wavefront`: the compiled expansion loop and its rollback.
- :mod:`~detumbler.planning._neighbours`: compiled grid k-nearest search and distances.
- :mod:`~detumbler.planning._metric_knn`: compiled exact k-nearest search under a metric.
- :mod:`~detumbler.planning.trajectory`: timing a path within the joint limits (eqs. 21-25).
- :mod:`~detumbler.planning.spline`: eq. (24)'s clamped C2 spline, step 12's local cubics.
"""
