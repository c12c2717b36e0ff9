"""Finite-size magnetic heads: spheres at the filament's ends (the seed's first limitation, §4).

A sphere of radius ``a`` (in units of ``L``) is rigidly attached to an end link, its centre
on the link's axis one radius beyond the end node: ``c = x_N + a t_N`` (right end) or
``c = x_1 - a t_1`` (left end). It moves with the link, ``u_c = v + rho omega n`` with
``rho = l + a`` (right) or ``-a`` (left) from the link's left node, and adds Stokes drag

    F = -zeta_t u_c,   T_c = -zeta_r omega,   zeta_t = 6 pi mu a / (xi_perp L),
    zeta_r = 8 pi mu a**3 / (xi_perp L**3)

in the units of seed §2.3 (forces by ``L**2 xi_perp omega``). ``mu / xi_perp`` follows from
the filament's slenderness through the RFT coefficient the seed quotes,
``xi_perp = 4 pi mu / (ln(L / a_f) + 1/2)``, so ``zeta_t = 1.5 a (ln(L/a_f) + 1/2)`` and
``zeta_r = 2 a**3 (ln(L/a_f) + 1/2)``; ``filament_aspect = L / a_f`` (default
:data:`DEFAULT_ASPECT`) or the coefficients themselves may be given. The head's load on
its link about the left node adds the blocks

    Rvv += zeta_t I,   Rvw += zeta_t rho n,   Rww += zeta_t rho**2 + zeta_r

(with ``d Rvw / dtheta = -zeta_t rho t``): a local addition, so a headed filament keeps
the ``O(N)`` recursion (:func:`~magfil.model.mobility.block_velocities`). Sphere-filament
hydrodynamic interaction is neglected (as RFT neglects it between links). The head carries
its end's moment: :func:`head_moments` places it at the centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..groups import sphere_drags
from ..validation import require_above, require_at_least, require_choice, require_distinct
from .actuation import LinkMoment, LinkMoments
from .drag import ResistiveForceTheory, block_diagonal, quadratic_dissipation

DEFAULT_ASPECT = 100.0  # L / a_f of the filament when only the head's radius is given
ENDS = ("left", "right")


@dataclass(frozen=True)
class SphereHead:
    """A sphere of radius ``radius`` (fraction of L) at the ``end`` of the filament."""

    end: str
    radius: float
    filament_aspect: float = DEFAULT_ASPECT

    def __post_init__(self) -> None:
        require_choice("end", self.end, ENDS)
        object.__setattr__(self, "radius", require_at_least("radius", self.radius, 0.0))
        object.__setattr__(
            self, "filament_aspect", require_above("filament_aspect", self.filament_aspect, 1.0)
        )

    @property
    def translational_drag(self) -> float:
        """``zeta_t = 6 pi a mu / xi_perp`` (dimensionless, :func:`magfil.groups.sphere_drags`)."""
        return sphere_drags(self.radius, self.filament_aspect)[0]

    @property
    def rotational_drag(self) -> float:
        """``zeta_r = 8 pi a**3 mu / xi_perp`` (dimensionless)."""
        return sphere_drags(self.radius, self.filament_aspect)[1]

    def link(self, n_links: int) -> int:
        return 0 if self.end == "left" else n_links - 1

    def arm(self, n_links: int) -> float:
        """``rho``: the centre's distance along the link from its left node."""
        return -self.radius if self.end == "left" else 1.0 / n_links + self.radius


@dataclass(frozen=True)
class HeadedDrag:
    """RFT on the links plus the Stokes drag of spheres at the ends (a local hydrodynamics)."""

    rft: ResistiveForceTheory = ResistiveForceTheory()
    heads: tuple[SphereHead, ...] = ()
    local: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "heads", tuple(self.heads))
        require_distinct("the ends of the heads", [h.end for h in self.heads])

    @property
    def xi_perp(self) -> float:
        return self.rft.xi_perp

    @property
    def xi_par(self) -> float:
        return self.rft.xi_par

    def link_blocks(self, theta) -> tuple[np.ndarray, ...]:
        theta = np.asarray(theta, dtype=float)
        Rvv, Rvw, Rww, dRvv, dRvw, dRww = (b.copy() for b in self.rft.link_blocks(theta))
        n = theta.size
        for head in self.heads:
            i, rho = head.link(n), head.arm(n)
            zt, zr = head.translational_drag, head.rotational_drag
            t = np.array([math.cos(theta[i]), math.sin(theta[i])])
            nrm = np.array([-t[1], t[0]])
            Rvv[i] += zt * np.eye(2)
            Rvw[i] += zt * rho * nrm
            Rww[i] += zt * rho**2 + zr
            dRvw[i] += -zt * rho * t
        return Rvv, Rvw, Rww, dRvv, dRvw, dRww

    def resistance(self, theta) -> np.ndarray:
        return block_diagonal(*self.link_blocks(theta)[:3])

    def link_dissipation(self, theta, v, omega) -> np.ndarray:
        """Dissipation of each link with its head ``(N,)``."""
        return quadratic_dissipation(self.link_blocks(theta), np.asarray(v, float), np.asarray(omega, float))


def head_moments(left_moment: float, right_moment: float, heads, n_links: int) -> LinkMoments:
    """The two end moments, each at its head's centre where there is one (at the end node
    otherwise): in a uniform field only the link matters, in a gradient the position does."""
    at = {"left": 0.0, "right": 1.0}
    for head in heads:
        at[head.end] = head.arm(n_links) * n_links
    return LinkMoments(
        (LinkMoment(0, left_moment, at["left"]), LinkMoment(n_links - 1, right_moment, at["right"]))
    )


def headed_model(params, right: float = 0.0, left: float = 0.0, filament_aspect: float = DEFAULT_ASPECT):
    """The seed's filament of ``params`` with spheres of radius ``right`` / ``left`` (fractions
    of L; 0: no head) carrying the end moments; run it with ``simulate(params, model=...)``."""
    import dataclasses

    from .filament import FilamentModel

    heads = tuple(
        SphereHead(end, r, filament_aspect) for end, r in (("left", left), ("right", right)) if r > 0
    )
    plain = dataclasses.replace(params, head_radius=0.0, left_head_radius=0.0)
    model = FilamentModel.from_params(plain)
    return dataclasses.replace(
        model,
        drag=HeadedDrag(ResistiveForceTheory(params.drag_ratio), heads),
        sources=(head_moments(params.left_moment, params.right_moment, heads, params.n_links),),
    )
