"""An envelope kind outside the package: a raised-cosine (Hann) window,
E(tau) = amplitude sin^2(pi (tau - start) / length) on [start, start + length], else 0.
One class and its registration, through the public plugin API."""

import math
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from demol_compiler.plugin import EnvelopeShape, register_envelope


@register_envelope
class RaisedCosine(EnvelopeShape):
    """Raised-cosine envelope: peak amplitude (rad/ns) at start + length/2; start, length (ns)."""

    PARAMETERS: ClassVar[tuple[str, ...]] = ("amplitude", "start", "length")
    kind: Literal["raised_cosine"] = "raised_cosine"
    amplitude: float
    start: float = Field(ge=0.0)
    length: float = Field(gt=0.0)

    @staticmethod
    def evaluate(tau, p, xp=np):
        u = (tau - p[1]) / p[2]
        inside = (u >= 0.0) & (u <= 1.0)
        return xp.where(inside, p[0] * xp.sin(math.pi * u) ** 2, 0.0)

    @staticmethod
    def derivative(tau, p, xp=np):
        u = (tau - p[1]) / p[2]
        inside = (u >= 0.0) & (u <= 1.0)
        return xp.where(inside, p[0] * math.pi / p[2] * xp.sin(2.0 * math.pi * u), 0.0)

    def support(self):
        return self.start, self.start + self.length

    def describe(self):
        return f"raised cosine {self.start:.1f}+{self.length:.1f} ns"
