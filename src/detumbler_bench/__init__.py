"""The benchmark framework: OMPL benchmarks of our planners against OMPL's, on Dask.

``detumbler benchmark EXPERIMENT`` runs :func:`runner.run_experiment`,
``detumbler campaign FILE.toml`` :func:`runner.run_variants` on the variants
:mod:`campaign` reads. The experiments and their queries are in
:mod:`experiments` (planned through the OMPL adapter, :mod:`detumbler_ompl`);
each job runs as a Dask task (:mod:`tasks`, :mod:`engine`, :mod:`worker`) and
is stored in a results folder as it finishes (:mod:`folder`); :mod:`logs` and
:mod:`report` merge the OMPL logs into a Planner Arena database, tables and
plots. :mod:`problems` holds the problems of the benchmark scripts
(``benchmarks/*.py``).

Dask (``dask[distributed]``) is an optional dependency:
``pip install "detumbler[bench]"`` installs it.
"""
