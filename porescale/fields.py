"""Shared per-particle fields computed on demand, with declared dependencies.

A model lists the fields it reads in ``requires``; the engine's plan takes the closure of those
requirements over ``FIELDS`` and computes exactly those, in dependency order, after each pair
cache update.  A field is computed once per update however many models read it.  Plugins may add
fields with ``register_field``.

Fields the kernel correction provides itself (``shepard``, ``correction_matrix``) are listed with
``provided_by='correction'``: they exist when the selected correction computes them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from porescale.correction import velocity_gradient


@dataclass(frozen=True)
class FieldDef:
    name: str
    requires: tuple[str, ...] = ()
    compute: Callable | None = None  # compute(sim) -> np.ndarray
    description: str = ""
    provided_by: str = ""


FIELDS: dict[str, FieldDef] = {}


def register_field(fdef: FieldDef) -> None:
    if fdef.name in FIELDS and FIELDS[fdef.name] != fdef:
        raise ValueError(f"field {fdef.name!r} is already defined")
    FIELDS[fdef.name] = fdef


def _velocity_gradient(sim) -> np.ndarray:
    p = sim.particles
    pairs = sim.pairs
    out = np.empty((p.count, 2, 2))
    velocity_gradient(pairs.ptr, pairs.idx, pairs.grad_corr, p.volume, p.velocity, out)
    return out


register_field(FieldDef("shepard", description="Shepard sum S_i = sum_j V_j W_ij (Eq. 13)", provided_by="correction"))
register_field(FieldDef("correction_matrix", description="Bonet-Lok L_i (Eq. 15-16)", provided_by="correction"))
register_field(FieldDef("velocity_gradient", compute=_velocity_gradient,
                        description="d v_a / d x_b with the configured (corrected) gradient"))


def resolve(required: list[str]) -> list[FieldDef]:
    """Dependency-ordered list of the fields needed for ``required`` (unknown names raise)."""
    order: list[FieldDef] = []
    seen: set[str] = set()

    def visit(name: str, chain: tuple[str, ...]) -> None:
        if name in seen:
            return
        if name in chain:
            raise ValueError(f"cyclic field dependency: {' -> '.join(chain + (name,))}")
        if name not in FIELDS:
            raise KeyError(f"unknown field {name!r}; known: {', '.join(sorted(FIELDS))}")
        for dep in FIELDS[name].requires:
            visit(dep, chain + (name,))
        seen.add(name)
        order.append(FIELDS[name])

    for name in required:
        visit(name, ())
    return order
