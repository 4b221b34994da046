"""Can the loops close? The rigid kinematics of a mechanism checked before it is run.

`loop_closure(mech)` compiles the rigid formulation of the mechanism (elastic links as rigid
bodies of their undeformed length) and

1. assembles it at t = 0: the least-squares closure (`loop_gap.nearest_closure`) from the
   model's initial joint angles; a cut joint whose closure gap stays above the tolerance cannot
   close with any joint angles;
2. sweeps the position analysis over the drives' motion, continuing from the previous
   solution: one period for periodic drives (constant speed of a revolute joint: 2π/|ω|;
   harmonic: 2π/frequency), the spin-up and one revolution at the final speed for a spin-up law
   (T_s + 2π/ω_s: every crank angle it will reach, at least once), the step for a smooth step
   (0 … end_time), and the analyses' end time for other drives (prismatic constant speed,
   Python functions). 360 positions per period of the fastest periodic drive (a crank angle
   step of 1°), at most 3600; the first time a loop cannot close is refined by bisection.

A failure is reported with its geometric reason: for a four-bar (four revolute joints through
ground, driven at a ground pivot) the four lengths, the Grashof condition and the distance from
the crank pin to the rocker pivot against coupler ± rocker at the crank angle where it fails;
for any other loop the cut joint whose attachment points cannot meet and their gap.

**Severity.** A loop of rigid bodies that cannot close cannot move: an *error* (a gap above
`ASSEMBLY_TOL` = 1e-12 m, the tolerance `run` assembles to). A loop with elastic links can be
closed by deforming them: a *warning*, with the strain that needs (gap / elastic length of the
loop), when the gap exceeds 1e-6 of the loop's perimeter, and an *error* where that strain is
beyond what its links carry (`closing_strain`: E·ε above a link's `yield_strength`, else the
strain range of its element family): the links would yield, or leave the range of their
strain measure, before the loop closed. That limit is applied in the plane (dim = 2), where
the gap lies in the plane of the links and the mean axial strain is the measure (exact where
the links lock in line); in space a gap out of the loop's plane (a tilted pin) is closed by
bending at far less strain, so a spatial elastic loop stays a warning. Below that the strain is under about
1e-6 (0.07 MPa in aluminium, 0.2 MPa in steel): an assembly offset (a pin placed to a few
digits, a slightly tilted joint) that the links take up trivially, smaller than fabrication
tolerances; `assemble` closes it with the least strain energy and the run goes on. A failure
after the end of the transient analyses (`t_end`) is a warning only. A rigid loop whose joint
block of the constraint Jacobian loses rank at t = 0 (redundant or at a dead point) is an error
too (`run` refuses it). Dead points passed during the sweep without a gap are not reported.

**In space** (dim = 3) a loop's redundant rows are no error (`redundancy`: a Bricard linkage or
a planar loop of spatial revolute joints is over-constrained; `run` drops the dependent rows):
the report's `notes` say, per cut joint, how many of its rows are redundant and the mobility;
a loop that cannot move, a drive the loops hold fixed and a start at a dead point are errors
(`redundancy.check_spatial_loops`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..drives import ConstantSpeed, Harmonic, SmoothStep, SpinUp
from ..errors import ModelError, Problem
from ..kane.constraints import constraint_rows
from ..model.model import Model
from ..model.topology import build_topology
from ..spec import JOINT_TYPES
from .assembly import ASSEMBLY_TOL, dependent_joints
from .closing_strain import StrainLimit, loop_strain_limit
from .loop_gap import LoopSolver
from .loop_geometry import Loop, attachment_points, four_bar, grashof, loops, side
from .redundancy import check_spatial_loops

__all__ = ["ELASTIC_GAP", "ClosureFinding", "ClosureReport", "loop_closure", "sweep_window"]

ELASTIC_GAP = 1e-6     # gap / loop perimeter above which an elastic loop is warned about
SAMPLES = 360


@dataclass(frozen=True)
class ClosureFinding:
    """One loop that cannot close.

    Attributes:
        joint: the cut joint of the loop; severity: "error" or "warning"; message, fix: text.
        time: first time [s] it cannot close; drives: ((joint, value, unit), ...) there.
        gap: the largest closure gap [m] found; links: the elastic links of the loop;
        strain: gap / elastic length of the loop (None for a rigid loop); limit: the
        `closing_strain.StrainLimit` of its links (None: a rigid loop, or links without one).
    """

    joint: str
    severity: str
    message: str
    fix: str
    time: float | None = None
    drives: tuple = ()
    gap: float = 0.0
    links: tuple = ()
    strain: float | None = None
    limit: StrainLimit | None = None

    @property
    def beyond_limit(self) -> bool:
        """Whether closing the loop needs a strain beyond what its elastic links carry."""
        return (self.strain is not None and self.limit is not None
                and self.strain > self.limit.strain)

    def as_problem(self) -> Problem:
        """The finding as a `Problem` (item, message, fix)."""
        return Problem(self.joint, self.message, self.fix)


@dataclass(frozen=True)
class ClosureReport:
    """What `loop_closure` checked and found: the cut joints, the swept time window [s] (0:
    t = 0 only) and number of positions, the findings (errors first) and notes (text: the
    redundant rows and mobility of spatial loops)."""

    joints: tuple = ()
    window: float = 0.0
    samples: int = 0
    findings: tuple = field(default_factory=tuple)
    notes: tuple = ()

    @property
    def errors(self) -> list:
        """The findings of severity "error"."""
        return [f for f in self.findings if f.severity == "error"]

    @property
    def warnings(self) -> list:
        """The findings of severity "warning"."""
        return [f for f in self.findings if f.severity == "warning"]


def _coord_kind(model: Model, c: int) -> tuple[str, str]:
    """(joint name, coordinate kind: "angle" or "position") of coordinate c."""
    for jt in model.top.joints:
        if c in jt.coords:
            return jt.name, JOINT_TYPES[jt.type].coordinates[jt.coords.index(c)][0]
    return "?", "position"


def sweep_window(model: Model, t_end: float | None = None,
                 samples: int = SAMPLES) -> tuple[float, int]:
    """(window W [s], positions N) of the drive sweep (module doc); (0, 0) when nothing moves
    the loops."""
    windows, periods = [], []
    for c, d in zip(model.top.prescribed, model.p.drives):
        law, n = d.law, {k: float(v) for k, v in d.numbers.items()}
        angle = _coord_kind(model, c)[1] == "angle"
        w = period = None
        if law is ConstantSpeed and angle:
            w = period = 2 * math.pi / abs(n["speed"]) if n["speed"] else 0.0
        elif law is Harmonic and n["frequency"] > 0:
            w = period = 2 * math.pi / n["frequency"]
        elif law is SpinUp and angle and n["final_speed"]:
            period = 2 * math.pi / abs(n["final_speed"])
            w = n["spin_up_time"] + period
        elif law is SmoothStep:
            w = max(n["end_time"], 0.0)
        elif t_end is not None:
            w = t_end
        if w is not None:
            windows.append(w)
        if period:
            periods.append(period)
    window = max(windows, default=0.0)
    if not window > 0:
        return 0.0, 0
    n = samples if not periods else int(min(10 * samples,
                                            max(samples, math.ceil(samples * window
                                                                   / min(periods)))))
    return window, n


def _drive_values(model: Model, q) -> tuple:
    out = []
    for c in model.top.prescribed:
        name, kind = _coord_kind(model, c)
        out.append((name, float(q[c]), "rad" if kind == "angle" else "m"))
    return tuple(out)


def _fmt_drive(name, value, unit) -> str:
    if unit == "rad":
        deg = math.degrees(value)
        extra = f" ({deg % 360:.2f} deg mod 360)" if abs(deg) >= 360 else ""
        return f"{name} at {deg:.2f} deg{extra}"
    return f"{name} at {value:.6g} m"


def _where(model, t, q) -> str:
    drives = ", ".join(_fmt_drive(*d) for d in _drive_values(model, q))
    return f"t = {t:.6g} s" + (f" ({drives})" if drives else "")


def _bisect(solver, joint, tol, ta, qa, tb, iterations=24):
    """First time in (ta, tb] where `joint` cannot close (ta closes from qa): (t, LoopGap)."""
    for _ in range(iterations):
        tm = 0.5 * (ta + tb)
        near = solver.nearest(tm, qa)
        if near.gaps[joint] > tol:
            tb = tm
        else:
            ta, qa = tm, near.q
    return tb, solver.nearest(tb, qa)


def _reason(model: Model, loop: Loop, q, gap: float) -> str:
    """The geometric reason the loop is open at q, where its closure gap is `gap` [m]: for a
    four-bar the two lengths that cannot meet, the four lengths and the Grashof condition; for
    any other loop the cut joint's attachment points and their gap."""
    name = model.top.joints[loop.cut].name
    fb = four_bar(model, loop)
    if fb is None:
        bodies = [model.top.joints[loop.cut].parent_body, model.top.joints[loop.cut].child_body]
        on = " and ".join("ground" if b < 0 else model.top.bodies[b].name for b in bodies)
        return (f"the attachment points of cut joint {name!r} (on {on}) cannot meet: they stay "
                f"{gap:.4g} m apart at best")
    pa, pc = (np.asarray(x) for x in attachment_points(model, np.asarray(q)))
    pts = (pa, pc)
    pin = pts[side(model, fb.crank_pin, fb.crank_body)][fb.crank_pin]
    pivot = pts[side(model, fb.rocker_joint, -1)][fb.rocker_joint]
    e = float(np.linalg.norm(pin - pivot))
    L = fb.lengths
    b, c = L["coupler"], L["rocker"]
    crank = model.top.joints[fb.crank_joint]
    theta = math.degrees(float(q[crank.coords[0]]))
    at = f"at crank angle {theta:.2f} deg ({crank.name})"
    if e > b + c:
        what = (f"coupler + rocker = {b:.4g} + {c:.4g} = {b + c:.4g} m < distance from the "
                f"crank pin to the rocker pivot = {e:.4g} m {at}")
    else:
        what = (f"|coupler − rocker| = |{b:.4g} − {c:.4g}| = {abs(b - c):.4g} m > distance "
                f"from the crank pin to the rocker pivot = {e:.4g} m {at}")
    return (f"{what}. Four-bar: ground {L['ground']:.4g} m, crank {fb.crank!r} "
            f"{L['crank']:.4g} m, coupler {fb.coupler!r} {b:.4g} m, rocker {fb.rocker!r} "
            f"{c:.4g} m; {grashof(L)}")


def _loop_bodies(model: Model, loop: Loop) -> str:
    """The loop's body names in order around it, starting after ground when it is in it."""
    bodies = list(loop.bodies)
    if -1 in bodies:
        g = bodies.index(-1)
        bodies = bodies[g + 1:] + bodies[:g]
    return ", ".join(model.top.bodies[b].name for b in bodies)


def _lengths(model: Model, loop: Loop) -> str:
    """The loop's bodies with their lengths between the loop's joints ("crank 0.08 m, ...")."""
    return ", ".join(f"{'ground' if b < 0 else model.top.bodies[b].name} {x:.4g} m"
                     for b, x in zip(loop.bodies, loop.lengths))


def _finding(model, loop, t_fail, q_fail, worst, t_end, limit=None) -> ClosureFinding:
    """The finding of a loop that cannot close from t_fail [s] (at q_fail); worst: (largest
    gap [m], its time [s], its q); limit: the `StrainLimit` of its elastic links (or None)."""
    name = model.top.joints[loop.cut].name
    gap, t_w, q_w = worst
    what = f"the loop closed by {name!r} ({_loop_bodies(model, loop)})"
    rigidly = " as a rigid mechanism" if loop.links else ""
    if t_fail == 0.0:
        when = (f"cannot close{rigidly} at the start, {_where(model, 0.0, q_fail)}, closure "
                f"gap {gap:.4g} m")
    else:
        when = f"cannot close{rigidly} from {_where(model, t_fail, q_fail)} on"
    if t_w != t_fail:
        when += f"; the gap grows to {gap:.4g} m at {_where(model, t_w, q_w)}"
    late = t_end is not None and t_fail > t_end
    after = f" (after the end of the analyses, t_end = {t_end:g} s)" if late else ""
    reason = _reason(model, loop, q_w, gap)
    fix = ("change the lengths or joint places of the loop or its drive's initial value, or "
           "limit the drive to the range where the loop closes"
           + ("; for the crank to turn fully, make the four-bar Grashof (s + l ≤ p + q) with "
              "the crank or the ground the shortest link" if four_bar(model, loop) else ""))
    drives = _drive_values(model, q_fail)
    if not loop.links:
        msg = f"{what} {when}: {reason}. Its bodies are rigid: it cannot move there{after}"
        return ClosureFinding(name, "warning" if late else "error", msg, fix, t_fail, drives,
                              gap)
    strain = gap / max(loop.link_length, 1e-12)
    msg = (f"{what} {when}: {reason}. The elastic link(s) {', '.join(loop.links)} would have "
           f"to deform to close it{after}: a gap of up to {gap:.4g} m, a strain of about "
           f"{strain:.2g} (gap / elastic length {loop.link_length:.4g} m in the loop)")
    if limit is not None and strain > limit.strain:
        msg += (f", {limit.exceeded(strain)}: the links cannot carry it, the loop cannot "
                f"close{after}")
        grashof_fix = fix[fix.index(";"):] if ";" in fix else ""
        fix = (f"change the lengths of the loop ({_lengths(model, loop)}) so that it closes "
               "as a rigid mechanism, or its joint places or drive's initial value, or limit "
               "the drive to the range where the loop closes" + grashof_fix)
        return ClosureFinding(name, "warning" if late else "error", msg, fix, t_fail, drives,
                              gap, loop.links, strain, limit)
    return ClosureFinding(name, "warning", msg, "if that deformation is not intended, " + fix,
                          t_fail, drives, gap, loop.links, strain, limit)


def _spatial(model, lps, q) -> tuple[list, tuple]:
    """(findings, notes) of the rank check of spatial loops at q (module doc)."""
    try:
        rk = check_spatial_loops(model, q)
    except ModelError as err:
        return [ClosureFinding(p.item, "error", p.message + f" at {_where(model, 0.0, q)}",
                               p.fix) for p in err.problems], ()
    rows = dict(constraint_rows(model))
    notes = []
    for lp in lps:
        name = model.top.joints[lp.cut].name
        gone = rk.dropped.get(name, ())
        what = (f"{len(gone)} of its {rows[name]} constraint rows redundant (row "
                f"{', '.join(str(k + 1) for k in gone)} of the joint type's, counted from 1, "
                "dropped in the run)" if gone else
                f"its {rows[name]} constraint rows independent")
        notes.append(f"loop {name!r} ({_loop_bodies(model, lp)}): {what}")
    notes.append(f"mobility {rk.mobility} with the drives released ({rk.coordinates} joint "
                 f"coordinates, rank {rk.rank} of {rk.rows} constraint rows), "
                 f"{rk.coordinates - rk.rank_free - len(model.top.prescribed)} with the "
                 "drives")
    return [], tuple(notes)


def _redundant(model, lps, q) -> list:
    ratio, names = dependent_joints(model, q)
    out = []
    for lp in lps:
        name = model.top.joints[lp.cut].name
        if name in names and not lp.links:
            out.append(ClosureFinding(
                name, "error", f"the rigid loop closed by {name!r} is redundant or at a dead "
                f"point at {_where(model, 0.0, q)}: the joint-coordinate block of the constraint "
                f"Jacobian loses rank (σ_min/σ_max = {ratio:.1e}), so `flexlink run` refuses it",
                "remove the redundant joint or replace it by one with fewer constraints (e.g. "
                "a slider instead of a revolute), or start the drive away from the dead point"))
    return out


def loop_closure(mech, *, t_end: float | None = None, samples: int = SAMPLES) -> ClosureReport:
    """Check that the loops of `mech` (a `Mechanism`) can close at t = 0 and over the drives'
    motion (module doc). t_end [s]: the end of the transient analyses (failures after it are
    warnings; the sweep window of non-periodic drives). Returns a `ClosureReport`; a mechanism
    that does not compile has nothing to report here (its compile errors say why)."""
    try:
        top, _, _ = build_topology(mech, "rigid")    # the structure first: packing costs more
        if not top.cut_joints:  # no loops (a quaternion's unit norm is no loop to close)
            return ClosureReport()
        model = mech.compile(formulation="rigid")
    except ModelError:
        return ClosureReport()
    top = model.top
    solver = LoopSolver(model)
    lps = loops(model)
    names = [top.joints[lp.cut].name for lp in lps]
    tols = {n: ASSEMBLY_TOL if not lp.links else max(ELASTIC_GAP * lp.perimeter, ASSEMBLY_TOL)
            for n, lp in zip(names, lps)}
    by_name = dict(zip(names, lps))
    # in space a gap may be closed by bending out of the loop's plane at far less strain than
    # the mean axial strain (a tilted pin): the limit is applied to planar loops only
    limits = {n: loop_strain_limit(mech, lp.links, top.dim) if lp.links and top.dim == 2
              else None for n, lp in zip(names, lps)}
    near = solver.nearest(0.0, np.asarray(model.p.q0), restarts=4)
    open0 = [n for n in names if near.gaps[n] > tols[n]]
    if open0:
        found = [_finding(model, by_name[n], 0.0, near.q, (near.gaps[n], 0.0, near.q), t_end,
                          limits[n]) for n in open0]
        return ClosureReport(tuple(names), 0.0, 1, tuple(sorted(found, key=_order)))
    notes = ()
    if top.dim == 3:
        found, notes = _spatial(model, lps, near.q)
    else:
        found = _redundant(model, lps, near.q)
    window, n = sweep_window(model, t_end, samples)
    first, worst = {}, {}
    t_prev, q_prev = 0.0, near.q
    for t in np.linspace(0.0, window, n + 1)[1:] if n else ():
        near = solver.nearest(float(t), q_prev)
        for nm in names:
            g = near.gaps[nm]
            if g <= tols[nm]:
                continue
            if nm not in first:
                first[nm] = _bisect(solver, nm, tols[nm], t_prev, q_prev, float(t))
            if g > worst.get(nm, (0.0,))[0]:
                worst[nm] = (g, float(t), near.q)
        t_prev, q_prev = float(t), near.q
    for nm, (tf, nf) in first.items():
        w = worst[nm] if worst[nm][0] >= nf.gaps[nm] else (nf.gaps[nm], tf, nf.q)
        found.append(_finding(model, by_name[nm], tf, nf.q, w, t_end, limits[nm]))
    return ClosureReport(tuple(names), window, n, tuple(sorted(found, key=_order)), notes)


def _order(f: ClosureFinding):
    return (f.severity != "error", f.time if f.time is not None else -1.0)
