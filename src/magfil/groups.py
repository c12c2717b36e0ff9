"""The dimensionless groups of magfil, in one place (seed §2.3; ``docs/model.md``).

Units: lengths by ``L``, time by ``1 / omega`` with ``omega`` the *reference* frequency,
forces by ``L**2 xi_perp omega``, fields by the reference strength ``b``. Then

    Sp = L (xi_perp omega / A)**(1/4)           viscous / elastic      (seed §2.3)
    Mn = (m0 + mL) b / (L**3 xi_perp omega)     magnetic / viscous     (seed §2.3)
    k  = N / Sp**4                              joint stiffness        (seed §2.1, k = A N / L)

A field of another frequency ``f omega`` and strength ``B b`` (``make_field(kind,
frequency=f, ...)`` with amplitudes ``B``) is the same problem in the time ``t' = f t`` with

    Sp' = Sp f**(1/4),    Mn' = Mn B / f                        (:func:`field_groups`)

so a waveform scaled by ``B`` at frequency ``f`` moves as the reference waveform at
``(Sp', Mn')``, ``f`` field cycles per ``2 pi`` of magfil time. Heads (``magfil.model.heads``)
add ``a / L`` and the sphere's drag over the filament's, through
``mu / xi_perp = (ln(L / a_f) + 1/2) / (4 pi)`` (:func:`viscosity_over_xi_perp`).
"""

from __future__ import annotations

import math


def sperm_number(length: float, xi_perp: float, omega: float, bending_stiffness: float) -> float:
    """``Sp = L (xi_perp omega / A)**(1/4)`` from dimensional values (any consistent units)."""
    return length * (xi_perp * omega / bending_stiffness) ** 0.25


def mason_number(total_moment: float, field: float, length: float, xi_perp: float, omega: float) -> float:
    """``Mn = (m0 + mL) b / (L**3 xi_perp omega)`` from dimensional values."""
    return total_moment * field / (length**3 * xi_perp * omega)


def spring_constant(sperm_number: float, n_links: int) -> float:
    """Dimensionless joint stiffness ``k = A N / L -> N / Sp**4`` (seed §2.1)."""
    return n_links / sperm_number**4


def field_groups(sperm_number: float, mason_number: float, amplitude: float = 1.0, frequency: float = 1.0):
    """``(Sp', Mn') = (Sp f**(1/4), Mn B / f)``: the groups in the field's own time and strength.

    ``amplitude = B`` scales every component of the field; ``frequency = f`` is in units of
    the reference ``omega``.

    Examples
    --------
    >>> field_groups(2.0, 1.0, amplitude=1.0, frequency=16.0)
    (4.0, 0.0625)
    """
    return sperm_number * frequency**0.25, mason_number * amplitude / frequency


def viscosity_over_xi_perp(filament_aspect: float) -> float:
    """``mu / xi_perp = (ln(L / a_f) + 1/2) / (4 pi)``, from the seed's ``xi_perp`` (§2.1)."""
    return (math.log(filament_aspect) + 0.5) / (4 * math.pi)


def sphere_drags(radius: float, filament_aspect: float) -> tuple[float, float]:
    """Dimensionless Stokes drags of a sphere of radius ``a`` (fraction of ``L``):
    ``(6 pi a, 8 pi a**3) mu / xi_perp`` (forces by ``L**2 xi_perp omega``)."""
    ratio = viscosity_over_xi_perp(filament_aspect)
    return 6 * math.pi * radius * ratio, 8 * math.pi * radius**3 * ratio
