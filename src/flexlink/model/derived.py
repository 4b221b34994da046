"""Derived constants of a model's parameters: filled at a program's entry, never stale.

The step reads some constants that are functions of the packed parameters only: the chain
pass's group constants (`model.chain_plan.ChainConstants`: attachment frames, inverse child
frames, joint parameters, border-node positions, cut-joint frames) and each element family's
`LinkFamily.constants` (shape matrices at the Gauss points, section and inertia integrals).
Computed inside the time loop they would be recomputed at every step (XLA does not hoist them
out of the loop's conditionals); stored at pack time they would go stale when a parameter is
changed afterwards (`eqx.tree_at` on `model.p`, a sweep's stacked parameters).

So `pack` leaves them empty (None), and `with_derived(model)` computes them from the
parameters at the entry of every stored program (`flexlink.programs`), outside its loops: a
handful of operations once per call, traced functions of the parameters (sweeps vmap them,
gradients flow through them). Code that runs on a model without them (a direct call of the
residual, the results of a `Solution`) computes them where it reads them (`chain_constants_of`,
`element_constants_of`): slower, never wrong.
"""
from __future__ import annotations

import dataclasses

import jax.numpy as jnp

from ..elements.family import FAMILIES
from .chain_plan import ChainConstants, chain_constants
from .model import Model


def chain_constants_of(model: Model) -> ChainConstants:
    """The model's chain constants: the filled ones, or computed from its parameters."""
    p = model.p
    if p.chain is not None:
        return p.chain
    return chain_constants(jnp, model.top, p.parent_frame, p.child_frame, p.joint_param,
                           p.node_pos)


def element_constants_of(model: Model, f: int):
    """Family f's `LinkFamily.constants`: the filled ones, or computed from its elements'
    parameters (None for a family without constants)."""
    c = model.p.element_constants
    if c:
        return c[f]
    return FAMILIES[model.top.families[f].name].constants(model.p.elements[f])


def with_derived(model: Model) -> Model:
    """`model` with its derived constants computed from its parameters (module doc)."""
    p = model.p
    elem = tuple(FAMILIES[ft.name].constants(el)
                 for ft, el in zip(model.top.families, p.elements))
    chain = chain_constants(jnp, model.top, p.parent_frame, p.child_frame, p.joint_param,
                            p.node_pos)
    return dataclasses.replace(model, p=dataclasses.replace(p, chain=chain,
                                                            element_constants=elem))
