"""Pure pair physics for stokes-cradle (no engine imports).

Every function takes SI values and returns SI values.  Equations and their sources are in
each docstring; the reference is ``../shared/PHYSICS.md`` and the dissertation
(Donahue 2011) in ``../shared/seed/``.
"""
