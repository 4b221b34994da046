"""Validity monitors: named checks of a finished transient run against the range of its model.

A run can complete and still be wrong: a moderate-rotation beam bent far beyond its range, a
link stressed beyond yield, energy created by a too-large step. After every run `simulate`
evaluates these checks over the saved states (`check_validity`); each finding is a
`ValidityWarning` naming the item, the time, the value, the limit and what to do, kept on
the `Solution` (``sol.warnings``), in the results file (attribute ``warnings``), in the run
summary of ``flexlink run`` and emitted as a Python `FlexlinkValidityWarning`.

Checks (`Monitors` sets their thresholds; None switches one off):

* ``elastic_rotation`` — the rotation of every deformed node frame relative to its link frame
  (for the moderate-rotation beam the nodal slope) against the range of the link's element
  family (`LinkFamily.max_elastic_rotation`: 0.3 rad for ``moderate_rotation``, unlimited
  for ``large_rotation`` and ``reissner``) or a limit in rad;
* ``strain`` — the axial strain against the range of the family's strain measure
  (`LinkFamily.max_axial_strain`: 1 % for ``moderate_rotation`` (small strain: κ = v'' of the
  undeformed length, linear axial field), 20 % for ``large_rotation`` and ``reissner``
  (Green–Lagrange strain with a linear law, valid for moderate strains: at 20 % it differs
  from a law linear in the engineering strain by 10 %)) or a limit;
* ``stress`` — the peak fibre stress against the link's `ElasticLink.yield_strength` or a
  limit in Pa (links without fibre stresses are skipped);
* a full meshed link's ``strain`` and ``stress`` from its von Mises stress (its equivalent
  strain σ_vm/E; `flexlink.results.mesh_monitors`);
* ``joint_limit`` and ``effort`` — joint coordinates outside their limits, controller and
  drive torques beyond the joints' effort limits (`flexlink.results.limit_monitors`);
* ``energy`` and ``numerical_dissipation`` — the energy balance
  (`flexlink.results.energy_balance`): energy not explained by the work of drives and loads,
  the Rayleigh dissipation and (at ρ∞ < 1) the numerical dissipation, and the numerical
  dissipation itself, relative to the energy scale, beyond the quadrature uncertainty of the
  work integrals (judged only where every step is saved or nothing does work: see
  `EnergyBalance.resolved`).
"""
from __future__ import annotations

import difflib
import math
import warnings as _warnings
from dataclasses import asdict, dataclass
from typing import Literal, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from pydantic import BaseModel, ConfigDict, model_validator

from ..programs import stored
from ..frames import vee
from ..elements.family import FAMILIES, family_for
from ..errors import FlexlinkValidityWarning
from ..keys import key as _key
from ..kane.kinematics import nodal_vectors
from .energy_balance import EnergyBalance, energy_balance
from .stresses import link_stresses

_KEYWORD = {"elastic_rotation": "family", "strain": "family", "stress": "yield",
            "joint_limit": "joint", "effort": "joint"}
_NO_NUMBER = ("joint_limit", "effort")
_MEANING = {"elastic_rotation": "a number > 0 [rad], \"family\" (the range of the link's "
                                "element family) or false (off)",
            "strain": "a number > 0 [-] (e.g. 0.01 for 1 %), \"family\" (the range of the "
                      "family's strain measure) or false (off)",
            "stress": "a number > 0 [Pa], \"yield\" (each link's yield_strength) or false (off)",
            "energy": "a number > 0 [-] (a fraction of the energy scale, e.g. 0.01) or false "
                      "(off)",
            "numerical_dissipation": "a number > 0 [-] (a fraction of the energy scale, e.g. "
                                     "0.05) or false (off)",
            "joint_limit": "\"joint\" (each joint's limit_lower, limit_upper) or false (off)",
            "effort": "\"joint\" (each joint's effort_limit) or false (off)"}


class Monitors(BaseModel):
    """Thresholds of the validity monitors (module doc); None (false in a model file's
    [monitors] table) switches a check off.

    elastic_rotation: "family" (default) or a limit [rad] for every link.
    strain: "family" (default) or a limit on |axial strain| [-] for every link.
    stress: "yield" (default: each link's yield_strength) or a limit [Pa] for every link.
    energy: the largest unexplained energy, as a fraction of the energy scale (default 0.01).
    numerical_dissipation: the largest energy the integrator's numerical damping may remove
        at ρ∞ < 1, as a fraction of the energy scale (default 0.05).
    joint_limit, effort: "joint" (default: each joint's limits, e.g. from a URDF) or None
        (`flexlink.results.limit_monitors`).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    elastic_rotation: float | Literal["family"] | None = _key(
        "family", unit="rad", allowed="> 0, \"family\" or false", type_text="number, string "
        "or false", doc="the largest rotation of a deformed node frame relative to its link "
        "frame: a limit for every link, \"family\" (each element family's range: 0.3 rad for "
        "moderate_rotation, none for the others) or false (off)")
    strain: float | Literal["family"] | None = _key(
        "family", unit="-", allowed="> 0, \"family\" or false", type_text="number, string or "
        "false", doc="the largest |axial strain| (a full meshed link: its von Mises stress / "
        "E): a limit (0.01 = 1 %), \"family\" (the range of the family's strain measure: 1 % "
        "for moderate_rotation and the plane-stress and solid elements, 20 % for the others) "
        "or false (off)")
    stress: float | Literal["yield"] | None = _key(
        "yield", unit="Pa", allowed="> 0, \"yield\" or false", type_text="number, string or "
        "false", doc="the largest fibre stress (a full meshed link: von Mises): a limit for "
        "every link, \"yield\" (each link's yield_strength; links without one are not "
        "checked) or false (off)")
    energy: float | None = _key(0.01, unit="-", allowed="> 0 or false", type_text="number or "
                               "false", doc="the largest energy not explained by the work of "
                               "drives and loads and the damping, as a fraction of the energy "
                               "scale max(T + U), or false (off)")
    numerical_dissipation: float | None = _key(
        0.05, unit="-", allowed="> 0 or false", type_text="number or false", doc="at rho_inf "
        "< 1: the largest energy the integrator's numerical damping may remove, as a fraction "
        "of the energy scale, or false (off)")
    joint_limit: Literal["joint"] | None = _key(
        "joint", unit="", allowed="\"joint\" or false", type_text="string or false",
        doc="joint coordinates against each joint's limit_lower and limit_upper (e.g. from a "
        "URDF): \"joint\" or false (off)")
    effort: Literal["joint"] | None = _key(
        "joint", unit="", allowed="\"joint\" or false", type_text="string or false",
        doc="the torque of each joint's controllers or drive against its effort_limit (e.g. "
        "from a URDF): \"joint\" or false (off)")

    @model_validator(mode="before")
    @classmethod
    def _check(cls, data):
        if not isinstance(data, dict):
            return data
        out, problems = normalize_monitors(data)
        if problems:
            raise ValueError("; ".join(problems))
        return out


def normalize_monitors(data: dict) -> tuple[dict, list[str]]:
    """(the settings with false → None and numbers as floats, one message per bad key) of a
    `Monitors` table (a model file's [monitors] or keyword arguments)."""
    problems, out = [], {}
    for key, v in data.items():
        if key not in _MEANING:
            near = difflib.get_close_matches(str(key).lower(), list(_MEANING), n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            problems.append(f"unknown key {key!r}{hint} (known: {', '.join(_MEANING)})")
        elif v is False or v is None:
            out[key] = None
        elif v == _KEYWORD.get(key, object()):
            out[key] = v
        elif (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
              and v > 0 and key not in _NO_NUMBER):
            out[key] = float(v)
        else:
            given = f'"{v}"' if isinstance(v, str) else repr(v)
            problems.append(f"{key} must be {_MEANING[key]}, got {given}")
    return out, problems


@dataclass(frozen=True)
class ValidityWarning:
    """One finding of a validity monitor.

    check: the monitor ('elastic_rotation', 'strain', 'stress', 'energy',
    'numerical_dissipation', 'joint_limit', 'effort'); item: the model item (a link or joint
    name, or the model name for the energy balance); time [s] of the peak; value and limit
    (in `unit`); message: what was found; remedy: what to do.
    """

    check: str
    item: str
    time: float
    value: float
    limit: float
    unit: str
    message: str
    remedy: str

    def __str__(self) -> str:
        return f"{self.message}: {self.remedy}"

    def as_dict(self) -> dict:
        """The fields as a plain dict (JSON-ready)."""
        return asdict(self)


class Validity(NamedTuple):
    """What `check_validity` returns: the warnings and the energy balance (None when the
    energy checks are off or the run has a single state)."""

    warnings: list
    energy_balance: EnergyBalance | None


def emit(found, stacklevel: int = 2) -> None:
    """Emit each warning as a Python `FlexlinkValidityWarning`."""
    for w in found:
        _warnings.warn(str(w), FlexlinkValidityWarning, stacklevel=stacklevel + 1)


def _eng(v: float, unit: str) -> str:
    """A value with an SI prefix, 3 significant digits (2.3e9 Pa → '2.3 GPa')."""
    for f, p in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(v) >= f:
            return f"{v / f:.3g} {p}{unit}"
    return f"{v:.3g} {unit}"


@stored("node_rotations", states=("q_hist",))
def _node_rotations(model, q_hist):
    """Per family (n_s, n_nodes_f): the rotation [rad] of each deformed node frame relative
    to its link frame (`LinkFamily.node_frame`)."""
    def one(q):
        nodes = nodal_vectors(model, q)
        out = []
        for f, ft in enumerate(model.top.families):
            def angle(x, u, fam=ft.kernel):
                fr = fam.node_frame(x, u)
                if fr.angle is not None:
                    return fr.angle
                if fr.R.shape[-1] == 2:
                    return jnp.arctan2(fr.R[1, 0], fr.R[0, 0])
                # space: the angle of the rotation (log map), atan2(|sin θ axis|, cos θ)
                v = vee(fr.R)
                c = 0.5 * (fr.R[0, 0] + fr.R[1, 1] + fr.R[2, 2] - 1.0)
                return jnp.arctan2(jnp.sqrt(v @ v + 1e-300), c)

            out.append(jax.vmap(angle)(model.p.node_pos[f], nodes[f]))
        return tuple(out)

    return jax.vmap(one)(q_hist)


def _peak(values, limit, t):
    """(peak |value|, its time index, its position index, first time index above `limit`)
    of an (n_s, n) array."""
    a = np.abs(values)
    it, k = np.unravel_index(int(np.argmax(a)), a.shape)
    first = int(np.argmax(np.any(a > limit, axis=1)))
    return float(a[it, k]), int(it), int(k), first


def _large_rotation_family(dim: int = 2) -> str | None:
    """The `beam` name of a family for elastic rotations of any size in a mechanism of
    dimension `dim` (in space the planar name whose spatial twin it is)."""
    for n, f in FAMILIES.items():
        if f.dim == 2 and f.large_rotation and f.max_elastic_rotation is None:
            twin = family_for(n, dim)
            if twin is not None and twin.large_rotation and twin.max_elastic_rotation is None:
                return n
    return None


def rotation_warnings(sol, limit) -> list[ValidityWarning]:
    """`elastic_rotation` findings: limit 'family' or a number [rad]."""
    model, out = sol.model, []
    rots = [np.asarray(r) for r in _node_rotations(model, jnp.asarray(sol.q))]
    for lt in model.top.links:
        fam = model.top.families[lt.family].kernel
        lim = fam.max_elastic_rotation if limit == "family" else limit
        if lim is None:
            continue
        r = rots[lt.family][:, lt.node0:lt.node0 + lt.n_nodes]
        peak, it, k, first = _peak(r, lim, sol.t)
        if peak <= lim:
            continue
        x = float(np.asarray(model.p.node_pos[lt.family])[lt.node0 + k, 0])
        if limit == "family":
            where = f"the range of beam = {fam.name!r} ({lim:g} rad)"
        else:
            where = f"the limit monitors.elastic_rotation = {lim:g} rad"
        alt = _large_rotation_family(model.top.dim)
        if fam.max_elastic_rotation is not None and peak > fam.max_elastic_rotation and alt:
            remedy = f"use beam = \"{alt}\" (elastic rotations of any size)"
        else:
            remedy = ("check that the link is meant to deform this much (stiffen it or reduce "
                      "its loads), or raise monitors.elastic_rotation")
        out.append(ValidityWarning(
            "elastic_rotation", lt.name, float(sol.t[it]), peak, float(lim), "rad",
            f"link {lt.name!r}: elastic rotation {peak:.3g} rad at t = {sol.t[it]:.4g} s "
            f"(node {k}, x = {x:.4g} m; above the limit from t = {sol.t[first]:.4g} s) "
            f"exceeds {where}", remedy))
    return out


def strain_warnings(sol, limit, stresses) -> list[ValidityWarning]:
    """`strain` findings: limit 'family' or a number [-], from the links' axial strains."""
    model, out = sol.model, []
    for lt in model.top.links:
        fam = model.top.families[lt.family].kernel
        s = stresses.get(lt.name)
        lim = fam.max_axial_strain if limit == "family" else limit
        if lim is None or s is None or "axial_strain" not in s.element:
            continue
        peak, it, k, first = _peak(s.element["axial_strain"], lim, sol.t)
        if peak <= lim:
            continue
        where = (f"the range of beam = {fam.name!r} ({100 * lim:.3g} %)" if limit == "family"
                 else f"the limit monitors.strain = {lim:g}")
        alt = _large_rotation_family(model.top.dim)
        alt_fam = family_for(alt, model.top.dim) if alt else None
        if limit == "family" and alt_fam is not None and fam.name != alt_fam.name and \
                (alt_fam.max_axial_strain or math.inf) > peak:
            remedy = (f"stiffen the link or reduce its loads, or use beam = \"{alt}\" "
                      f"(Green–Lagrange strain, up to {100 * alt_fam.max_axial_strain:.3g}"
                      " %)")
        else:
            remedy = ("stiffen the link or reduce its loads; beyond moderate strain the result "
                      "depends on the material law (flexlink's beams are linear elastic in "
                      "their strain measure): check that the material behaves so")
        out.append(ValidityWarning(
            "strain", lt.name, float(sol.t[it]), peak, float(lim), "1",
            f"link {lt.name!r}: axial strain {peak:.3g} ({100 * peak:.3g} %) at t = "
            f"{sol.t[it]:.4g} s (element {k}, x = {s.x_mid[k]:.4g} m; above the limit from "
            f"t = {sol.t[first]:.4g} s) exceeds {where}", remedy))
    return out


def stress_warnings(sol, limit, stresses) -> list[ValidityWarning]:
    """`stress` findings: limit 'yield' (each link's yield strength) or a number [Pa]."""
    out = []
    for name, s in stresses.items():
        lim = s.section.get("yield_strength") if limit == "yield" else limit
        env = s.envelope(sol.t)
        if lim is None or env is None or env["sigma_max"] <= lim:
            continue
        what = "the yield strength" if limit == "yield" else "the limit monitors.stress ="
        out.append(ValidityWarning(
            "stress", name, env["time"], env["sigma_max"], float(lim), "Pa",
            f"link {name!r}: fibre stress {_eng(env['sigma_max'], 'Pa')} at t = "
            f"{env['time']:.4g} s (x = {env['x']:.4g} m, {env['side']} side) exceeds {what} "
            f"{_eng(lim, 'Pa')}",
            "the link would yield and its elastic model no longer holds: reduce the loads or "
            "drive speeds, or strengthen the section (larger A and I, or a stronger material)"))
    return out


def energy_warnings(sol, bal: EnergyBalance, monitors: Monitors) -> list[ValidityWarning]:
    """`energy` and `numerical_dissipation` findings of an `EnergyBalance`: a share of the
    energy scale beyond its threshold plus the quadrature uncertainty of the work terms
    (none where the balance is not `resolved`)."""
    out = []
    if bal.scale <= 0 or bal.t.size < 2 or not bal.resolved:
        return out
    name = sol.model.top.name
    dt = f"dt (now {sol.dt:g} s)"
    rem = bal.remainder
    if monitors.energy is not None and bal.unexplained > monitors.energy + bal.quadrature:
        if bal.numerically_damped or bal.created >= bal.error:
            it = int(np.argmax(rem))
            what = "energy created"
        else:
            it = int(np.argmax(np.abs(rem)))
            what = "energy balance error"
        out.append(ValidityWarning(
            "energy", name, float(bal.t[it]), bal.unexplained, monitors.energy, "1",
            f"model {name!r}: {what} {abs(rem[it]):.3g} J ({100 * bal.unexplained:.3g} % of the "
            f"energy scale {bal.scale:.3g} J) at t = {bal.t[it]:.4g} s, beyond the work of the "
            f"drives and loads and the damping (limit {100 * monitors.energy:.3g} %)",
            f"reduce {dt}: the step does not resolve the motion"))
    lim = monitors.numerical_dissipation
    if lim is not None and bal.numerical_dissipation > lim + bal.quadrature:
        it = int(np.argmin(rem))
        out.append(ValidityWarning(
            "numerical_dissipation", name, float(bal.t[it]), bal.numerical_dissipation, lim,
            "1", f"model {name!r}: the integrator's numerical damping (rho_inf = "
            f"{bal.rho_inf:g}) removed {-rem[it]:.3g} J ({100 * bal.numerical_dissipation:.3g} "
            f"% of the energy scale {bal.scale:.3g} J) by t = {bal.t[it]:.4g} s (limit "
            f"{100 * lim:.3g} %)",
            f"reduce {dt} or raise rho_inf toward 1: numerical damping is meant for the "
            "unresolved high frequencies, here it takes energy from the resolved motion"))
    return out


def check_validity(sol, monitors: Monitors | None = None) -> Validity:
    """Evaluate the validity monitors on a transient `Solution` (module doc).

    Args:
        sol: the solution (its saved states; a failed run's states up to the failure).
        monitors: the thresholds, `Monitors` or a dict of its settings (default
            `Monitors()`); None: no checks.
    Returns:
        `Validity(warnings, energy_balance)`: the `ValidityWarning`s (none: every check
        passed) and the `EnergyBalance` (None when the energy checks are off).
    """
    if monitors is None:
        return Validity([], None)
    if isinstance(monitors, dict):
        monitors = Monitors(**monitors)
    if not isinstance(monitors, Monitors):
        raise TypeError(f"monitors must be flexlink.Monitors(...), a dict of its settings or "
                        f"None (no checks), got {monitors!r}")
    model, found = sol.model, []
    if not model.top.links:
        stresses = {}
    elif monitors.strain is not None or monitors.stress is not None:
        stresses = link_stresses(model, sol.q)
    else:
        stresses = {}
    if monitors.elastic_rotation is not None and model.top.links:
        found += rotation_warnings(sol, monitors.elastic_rotation)
    if monitors.strain is not None:
        found += strain_warnings(sol, monitors.strain, stresses)
    if monitors.stress is not None:
        found += stress_warnings(sol, monitors.stress, stresses)
    if model.top.links:                      # full meshed links: von Mises (`mesh_monitors`)
        from .mesh_monitors import mesh_warnings
        found += mesh_warnings(sol, monitors.strain, monitors.stress)
    from .limit_monitors import effort_warnings, joint_limit_warnings
    if monitors.joint_limit is not None:
        found += joint_limit_warnings(sol)
    if monitors.effort is not None:
        found += effort_warnings(sol)
    bal = None
    if (monitors.energy is not None or monitors.numerical_dissipation is not None) \
            and np.asarray(sol.t).size >= 2:
        bal = energy_balance(sol)
        found += energy_warnings(sol, bal, monitors)
    return Validity(found, bal)
