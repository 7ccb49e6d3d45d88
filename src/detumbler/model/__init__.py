"""The robot model: DH kinematics (eqs. 1-10), the generated URDF/SRDF, Pinocchio and coal.

Modules: :mod:`~detumbler.model.dh` (table 5 and eq. 1),
:mod:`~detumbler.model.urdfgen` (the URDF/SRDF generator),
:mod:`~detumbler.model.robot` (loading into Pinocchio),
:mod:`~detumbler.model.collision` (coal collision checking).
"""
