"""A new field in one file: a triangle wave B(t) = (bx, by tri(w t)), registered as "triangle".

tri(x) = (2 / pi) arcsin(sin x) rises linearly from -1 to 1 and back over each period. Import
this module and the kind works everywhere a field is named:
``FilamentParams(sperm_number=2, field={"kind": "triangle"})``, ``make_field("triangle")``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from magfil.model.fields import UniformField, register_field
from magfil.validation import require_positive, require_real


@dataclass(frozen=True)
class TriangleField(UniformField):
    """``B(t) = (bx, by (2/pi) arcsin(sin(frequency t)))``, uniform in space."""

    bx: float = 1.0
    by: float = 1.0
    frequency: float = 1.0

    def __post_init__(self) -> None:  # input rules come from magfil.validation
        object.__setattr__(self, "bx", require_real("bx", self.bx))
        object.__setattr__(self, "by", require_real("by", self.by))
        object.__setattr__(self, "frequency", require_positive("frequency", self.frequency))

    def value(self, t: float) -> tuple[float, float]:
        # UniformField derives __call__, gradient (zero) and hessian (zero) from this.
        return (self.bx, self.by * (2.0 / math.pi) * math.asin(math.sin(self.frequency * t)))


register_field("triangle", TriangleField)
