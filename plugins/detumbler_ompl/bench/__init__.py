"""OMPL benchmark suite: experiments, a crash-proof runner, reports.

``detumbler benchmark EXPERIMENT`` runs :func:`runner.run_experiment`.
"""
