"""Names of the planners' objectives, importable without numpy-heavy modules (CLI parsers).

:data:`detumbler.planning.objectives.OBJECTIVES` maps the same names to factories;
a test keeps the two in step.
"""

OBJECTIVE_NAMES = ("length", "jacobian-trace", "jacobian-trace-eq10", "platform-disturbance")

#: Default weight ``w`` of ``--objective platform-disturbance``
#: (cost = length + w * platform rotation travelled); see the README.
DEFAULT_DISTURBANCE_WEIGHT = 10.0
