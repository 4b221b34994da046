"""Responses written as text: reductions of results-file variables to one number.

The `--of` of `flexlink sensitivity` and the `of` key of an [[analysis]] type = "sensitivity"
table. Grammar::

    expression := REDUCTION "(" argument [ "," "over" "=" AXES ] ")"
    argument   := VARIABLE [ "[" INDEX "]" ] | expression
    REDUCTION  := peak | max | min | mean | final | initial
    AXES       := all | time

Reductions (of the values over the axes reduced):

* ``peak``: max |x| (the largest magnitude), e.g. ``peak(coupler_fibre_stress)``: the largest
  |σ| over the nodes, both fibres and every saved time;
* ``max``, ``min``: the largest and smallest value; ``mean``: the mean (over time: of the
  saved states, equally weighted);
* ``final``, ``initial``: the value at the last or the first saved time (time only).

``over = all`` (the default for peak, max, min, mean) reduces over every axis: time and the
variable's own (nodes, stations, elements, fibre sides); ``over = time`` only over time, so
``max(peak(coupler_transverse, over = time))`` is the same as ``peak(coupler_transverse)`` and
``mean(peak(rocker_bending_moment, over = time))`` the mean along the link of the peak moment.
``NAME[K]`` picks entry K (from 0; negative from the end) of the variable's first axis after
time (a node, station or element), e.g. ``max(coupler_transverse[4])``,
``final(rocker_tip_transverse)``. The expression must come to one number.

Variables, named as in the results file (`flexlink.results.dataset`), in the variable's unit:

* per joint with one coordinate: ``<joint>_angle`` [rad] (or ``_position`` [m]),
  ``<joint>_speed``, ``<joint>_acceleration``; driven joints ``<joint>_drive_force`` [N m or N]
  (the torque or force the drive applies);
* per elastic link: its nodal outputs over (time, node), ``<link>_axial``,
  ``<link>_transverse``, ``<link>_rotation`` (link frame; spatial links
  ``_transverse_y``, ``_transverse_z``, ``_twist``, ...), the tip's ``<link>_tip_axial``,
  ``<link>_tip_transverse``, ...; its section outputs (`flexlink.results.stresses`):
  per element ``<link>_axial_force``, ``<link>_shear_force``, ...; at the stations
  ``<link>_bending_moment``, ``<link>_curvature``, ``<link>_sigma_top``,
  ``<link>_sigma_bottom``; and ``<link>_fibre_stress`` [Pa]: both fibres, (time, node, side).

`parse_expression` checks the text against a model and returns an `Expression`, a hashable
function of a `flexlink.TracedSolution` (differentiable: a peak's gradient is that at its
argmax); `variables` lists what a model offers.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import ModelError, Problem
from ..kane.kinematics import nodal_vectors
from ..kane.constraints import constraint_jacobian
from ..kane.residual import residual
from ..model.model import Model

__all__ = ["REDUCTIONS", "Expression", "Variable", "parse_expression", "variables"]

#: reduction name → what it does (the grammar of the module doc)
REDUCTIONS = {"peak": "max |x|", "max": "largest value", "min": "smallest value",
              "mean": "mean value", "final": "value at the last saved time",
              "initial": "value at the first saved time"}
_TIME_ONLY = ("final", "initial")


@dataclass(frozen=True)
class Variable:
    """A results-file variable of a traced solution: unit, long name, shape after time,
    and fn(sol) → (n_s, *shape)."""

    name: str
    unit: str
    long_name: str
    shape: tuple
    fn: Callable


def _link_variables(model: Model) -> list[Variable]:
    out = []
    for lt in model.top.links:
        ft = model.top.families[lt.family]
        fam = ft.kernel
        sl = slice(lt.node0, lt.node0 + lt.n_nodes)

        def nodes(s, f=lt.family, sl=sl):
            return jax.vmap(lambda q: nodal_vectors(s.model, q)[f])(s.q)[:, sl]

        for k, (o, u, long) in enumerate(zip(fam.dof_outputs, fam.dof_units,
                                             fam.dof_long_names)):
            out.append(Variable(f"{lt.name}_{o}", u, f"{long} of the {lt.name} nodes",
                                (lt.n_nodes,), lambda s, k=k, nodes=nodes: nodes(s)[..., k]))
            if o in ("axial", "transverse", "transverse_y", "transverse_z", "twist"):
                out.append(Variable(f"{lt.name}_tip_{o}", u, f"{long} of the {lt.name} tip",
                                    (), lambda s, k=k, nodes=nodes: nodes(s)[:, -1, k]))
        n_st = lt.n_elem + 1
        for o, (where, u, long) in fam.section_info.items():
            shape = (lt.n_elem,) if where == "element" else (n_st,)
            out.append(Variable(f"{lt.name}_{o}", u, f"{long} of {lt.name}", shape,
                                lambda s, n=lt.name, o=o: s.section_output(n, o)))
        if "sigma_top" in fam.section_info:
            out.append(Variable(f"{lt.name}_fibre_stress", "Pa", f"fibre stress of {lt.name} "
                                "(both fibres)", (n_st, 2),
                                lambda s, n=lt.name: s.fibre_stress(n)))
    return out


def _drive_force(s, c):
    """The drive's generalized force r + Γᵀλ on coordinate c over time."""
    def one(t, q, qd, qdd, lam):
        r = residual(s.model, q, qd, qdd, t)
        if s.model.top.n_constraints:
            r = r + constraint_jacobian(s.model, q).T @ lam
        return r[c]
    return jax.vmap(one)(s.t, s.q, s.qd, s.qdd, s.lam)


def _joint_variables(model: Model) -> list[Variable]:
    from ..spec import JOINT_TYPES

    out = []
    for jt in model.top.joints:
        kinds = JOINT_TYPES[jt.type].coordinates
        if len(jt.coords) != 1 or len(kinds) != 1:
            continue
        (c,), ((what, u),) = jt.coords, kinds
        out += [Variable(f"{jt.name}_{what}", u, f"{what} of joint {jt.name}", (),
                         lambda s, c=c: s.q[:, c]),
                Variable(f"{jt.name}_speed", f"{u}/s", f"{what} speed of joint {jt.name}", (),
                         lambda s, c=c: s.qd[:, c]),
                Variable(f"{jt.name}_acceleration", f"{u}/s²", f"{what} acceleration of "
                         f"joint {jt.name}", (), lambda s, c=c: s.qdd[:, c])]
        if c in model.top.prescribed:
            out.append(Variable(f"{jt.name}_drive_force", "N m" if u == "rad" else "N",
                                f"generalized force of the drive of joint {jt.name}", (),
                                lambda s, c=c: _drive_force(s, c)))
    return out


def variables(model: Model) -> dict[str, Variable]:
    """Every variable an expression can name for `model` (module doc), by name."""
    return {v.name: v for v in _joint_variables(model) + _link_variables(model)}


# --- the parser ---------------------------------------------------------------------------
_TOKEN = re.compile(r"\s*(?:([A-Za-z_][A-Za-z0-9_]*)|(-?\d+)|(.))")


def _tokens(text: str) -> list[str]:
    out = []
    for m in _TOKEN.finditer(text):
        tok = m.group(1) or m.group(2) or m.group(3)
        if tok and not tok.isspace():
            out.append(tok)
    return out


class _Parser:
    def __init__(self, text, where, known):
        self.toks, self.i, self.where, self.known, self.text = _tokens(text), 0, where, known, text

    def fail(self, what, fix):
        raise ModelError([Problem(self.where, f"{what} in {self.text!r}", fix)])

    def peek(self):
        return self.toks[self.i] if self.i < len(self.toks) else None

    def take(self, expected=None):
        tok = self.peek()
        if tok is None or (expected is not None and tok != expected):
            self.fail(f"expected {expected or 'more'!r}, found "
                      f"{'the end' if tok is None else repr(tok)}",
                      'write e.g. "peak(coupler_fibre_stress)" or "final(rocker_joint_angle)"')
        self.i += 1
        return tok

    def expression(self):
        name = self.take()
        if name not in REDUCTIONS:
            self.fail(f"{name!r} is not a reduction", "start with one of "
                      + ", ".join(REDUCTIONS) + ", e.g. peak(coupler_fibre_stress)")
        self.take("(")
        arg = self.expression() if self.peek() in REDUCTIONS and self.toks[
            self.i + 1:self.i + 2] == ["("] else self.variable()
        over = "time" if name in _TIME_ONLY else "all"
        if self.peek() == ",":
            self.take(",")
            self.take("over")
            self.take("=")
            over = self.take()
            if over not in ("all", "time") or (name in _TIME_ONLY and over != "time"):
                self.fail(f"over = {over!r} is not possible for {name}",
                          "write over = time" + ("" if name in _TIME_ONLY else " or over = all"))
        self.take(")")
        shape, timed = arg[-2:]
        if over == "time" and not timed:
            self.fail(f"{name}(..., over = time) of a value already reduced over time",
                      "reduce over time once (the inner reduction), then over the rest")
        return ("reduce", name, over, arg, () if over == "all" else shape, False)

    def variable(self):
        name = self.take()
        if name not in self.known:
            self.fail(f"unknown variable {name!r}", "name one of: " + ", ".join(self.known))
        var = self.known[name]
        index, shape = None, var.shape
        if self.peek() == "[":
            self.take("[")
            tok = self.take()
            self.take("]")
            if not shape:
                self.fail(f"{name} has one value per time: it takes no [index]",
                          f"write {name} without [..]")
            if not re.fullmatch(r"-?\d+", tok) or not -shape[0] <= int(tok) < shape[0]:
                self.fail(f"{name}[{tok}]: the index must be an integer in "
                          f"{-shape[0]}..{shape[0] - 1}", f"pick an entry 0..{shape[0] - 1}")
            index, shape = int(tok), shape[1:]
        return ("var", name, index, shape, True)


def _evaluate(node, sol, known):
    if node[0] == "var":
        _, name, index, _, _ = node
        x = known[name].fn(sol)
        return x if index is None else x[:, index]
    _, name, over, arg, _, _ = node
    x = _evaluate(arg, sol, known)
    if name == "final":
        return x[-1]
    if name == "initial":
        return x[0]
    axis = None if over == "all" else 0
    if name == "peak":
        return jnp.max(jnp.abs(x), axis=axis)
    return {"max": jnp.max, "min": jnp.min, "mean": jnp.mean}[name](x, axis=axis)


@dataclass(frozen=True)
class Expression:
    """A parsed response (module doc): ``expr(sol)`` → the scalar (jax) of a
    `TracedSolution`; text: as written; variable, unit: the variable it reduces and its unit
    (the value's unit). Hashable (a static argument of the traced programs)."""

    text: str
    tree: tuple
    variable: str
    unit: str

    def __call__(self, sol):
        """The value of the expression on a `TracedSolution` (a jax scalar)."""
        return _evaluate(self.tree, sol, variables(sol.model))


def parse_expression(text: str, model: Model, *, where: str = "of") -> Expression:
    """Parse `text` (module doc) against the variables of `model`; returns an `Expression`.
    Raises `ModelError` (item `where`) naming the mistake and the valid reductions or
    variable names."""
    known = variables(model)
    p = _Parser(str(text), where, known)
    if not p.toks:
        p.fail("empty expression", 'write e.g. "peak(coupler_fibre_stress)"')
    tree = p.expression()
    if p.peek() is not None:
        p.fail(f"unexpected {p.peek()!r} after the expression", "end it after its ')'")
    if tree[-2] != ():
        p.fail(f"the expression gives {int(np.prod(tree[-2]))} values per evaluation, not one",
               "reduce over all axes (the default of peak, max, min, mean) or pick an entry "
               "with NAME[K]")
    node = tree
    while node[0] == "reduce":
        node = node[3]
    return Expression(str(text), tree, node[1], known[node[1]].unit)
