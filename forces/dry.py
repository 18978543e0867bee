"""The seven dry (soft-sphere) normal contact laws of ch. 2 behind one registry.

Source: Donahue 2011, ch. 2.4.1, Table 2.1 (force laws), Table 2.2 (their qualitative
behaviour), Table 2.3 (inputs for R = 12.7 mm chrome and stainless spheres, fitted by
Stevens & Hrenya 2005 to two-body e and contact time); docs/physics.md section 3.

LAMMPS GRANULAR style: every law is a :class:`DryLaw` in :data:`DRY_LAWS`, keyed by the
names of :data:`stokes_cradle.forces.dry_names.DRY_LAW_NAMES`; each declares whether it keeps history
(``history``), the state it keeps (``state_names``), whether its raw formula can turn
attractive at the end of rebound (``can_attract``) and whether its force jumps at first
touch (``jumps_at_contact``).  Coefficients are checked where they are read, in
:meth:`DryLaw.parameters`.

Where the laws live: :mod:`stokes_cradle.forces.dry_base` (the :class:`DryLaw` face, the
conventions of xi, dxi, F and the state, Table 2.3 and the self-similar scaling to other
radii), :mod:`stokes_cradle.forces.dry_elastic` (Hertz, LSD, KK, LH: memoryless) and
:mod:`stokes_cradle.forces.dry_plastic` (WBCE, WBVE, Thornton: with history).  Their public
names are handed on here too (``from stokes_cradle.forces.dry import DryLaw, TABLE_2_3``
keeps working).
"""
from __future__ import annotations

from stokes_cradle.forces.dry_base import (
    HERTZ_TIME_CONSTANT, R_TABLE, TABLE_2_3, DryLaw, effective_modulus, hertz_constant, repulsive_only,
)
from stokes_cradle.forces.dry_elastic import Hertz, KuwabaraKono, LeeHerrmann, LinearSpringDashpot
from stokes_cradle.forces.dry_names import DRY_LAW_NAMES
from stokes_cradle.forces.dry_plastic import Thornton, WaltonBraunConstant, WaltonBraunVariable
from stokes_cradle.forces.errors import ParameterError

__all__ = [
    "DRY_LAWS", "dry_law",
    # handed on from the laws' modules (module docstring)
    "DryLaw", "TABLE_2_3", "R_TABLE", "HERTZ_TIME_CONSTANT", "effective_modulus", "hertz_constant",
    "repulsive_only", "Hertz", "LinearSpringDashpot", "KuwabaraKono", "LeeHerrmann", "WaltonBraunConstant",
    "WaltonBraunVariable", "Thornton",
]

#: The registry: name -> law (LAMMPS GRANULAR style), keys = DRY_LAW_NAMES.
DRY_LAWS: dict[str, DryLaw] = {
    law.name: law
    for law in (Hertz(), LinearSpringDashpot(), KuwabaraKono(), LeeHerrmann(),
                WaltonBraunConstant(), WaltonBraunVariable(), Thornton())
}
assert tuple(DRY_LAWS) == DRY_LAW_NAMES


def dry_law(name: str) -> DryLaw:
    """Look up a law by name (ParameterError naming the known ones)."""
    try:
        return DRY_LAWS[name]
    except KeyError:
        raise ParameterError(
            f"parameter law={name!r} is not allowed: expected one of {', '.join(DRY_LAWS)}"
        ) from None
