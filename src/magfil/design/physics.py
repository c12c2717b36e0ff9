"""From a physical filament to the dimensionless groups of seed §2.3 (SI floats in, floats out).

Pure functions of numbers, no units library: :mod:`magfil.design.units` turns text with
units into SI floats first. The groups, with ``omega = 2 pi f``:

* ``xi_par = 2 pi mu / (ln(L/a) - 1/2)``, ``xi_perp = 4 pi mu / (ln(L/a) + 1/2)``
  - resistive force theory, seed eq. (1);
* ``A = E I`` with ``I = pi a**4 / 4``, a solid circular cross-section of radius ``a``;
* ``Sp = L (xi_perp omega / A)**(1/4)``, ``Mn = (m0 + mL) b / (L**3 xi_perp omega)``,
  ``M0 = m0 / (m0 + mL)``, ``gamma = xi_perp / xi_par`` - seed §2.3.

``D`` is a displacement per cycle in units of ``L`` and a cycle lasts ``1/f``, so the mean
speed is ``U = D L f``.
"""

from __future__ import annotations

import math

MU_0 = 4e-7 * math.pi * 1.00000000055  # vacuum permeability in T m / A (CODATA 2018)
PAPER_DRAG_RATIO = 2.0  # gamma of the seed's simulations, the slender limit L/a -> oo (§2.3)
MIN_SLENDERNESS = 5.0  # L/a below which resistive force theory (seed eq. 1) is not used here


def drag_coefficients(viscosity: float, length: float, radius: float) -> tuple[float, float]:
    """``(xi_perp, xi_par)`` in Pa s (force per length per velocity), seed eq. (1)."""
    log = math.log(length / radius)
    return 4.0 * math.pi * viscosity / (log + 0.5), 2.0 * math.pi * viscosity / (log - 0.5)


def second_moment_of_area(radius: float) -> float:
    """``I = pi a**4 / 4`` in m^4, a solid circular cross-section."""
    return math.pi * radius**4 / 4.0


def magnet_moment(volume: float, remanence: float) -> float:
    """Moment ``m = B_r V / mu_0`` in A m^2 of a uniformly magnetised magnet of volume ``V``."""
    return remanence * volume / MU_0


def sperm_number(length: float, xi_perp: float, omega: float, bending_stiffness: float) -> float:
    """``Sp = L (xi_perp omega / A)**(1/4)`` (seed §2.3)."""
    return length * (xi_perp * omega / bending_stiffness) ** 0.25


def mason_number(total_moment: float, field: float, length: float, xi_perp: float, omega: float) -> float:
    """``Mn = (m0 + mL) b / (L**3 xi_perp omega)`` (seed §2.3)."""
    return total_moment * field / (length**3 * xi_perp * omega)


def speed(displacement_per_cycle: float, length: float, frequency: float) -> float:
    """Mean swimming speed ``U = D L f`` in m/s (``D`` in units of ``L`` per cycle)."""
    return displacement_per_cycle * length * frequency
