"""Campbell diagram: the frequencies and damping of a rotating system against its speed.

At each speed Ω of one constant-speed drive the modes are computed about the steady state
(`modes`: the equilibrium in the rotating frame with the centrifugal stiffening and, with
`gyroscopic`, the Coriolis terms). The speed is set in the compiled model's parameters (the
drive law's number in `Model.p.drives`), so every speed runs the same compiled programs.

Modes are paired across neighbouring speeds by the mass-weighted modal assurance criterion
(`modes.mac`, W = M of the later speed), maximized over all curves at once by the Hungarian
assignment (`scipy.optimize.linear_sum_assignment`): a curve follows one physical mode through
crossings and veerings, not the n-th lowest frequency. The MAC of each step is kept (a low value
says the speed grid is too coarse there). Where modes are degenerate at a speed (equal
frequencies, e.g. the flap and chord modes of a round beam at rest), their shapes are any basis
of one subspace: that basis is first turned to the neighbouring speed's shapes (the projections
onto the subspace), so the pairing and the labels see the physical modes.

Labels from each shape's kinetic energy (the mass matrix' diagonal) per direction in each
elastic link's frame, with â the spin axis seen from the link (its angular velocity per unit
drive speed): flapwise = along â (out of the plane of rotation), chordwise = in the plane of
rotation across the link, axial = along the link, torsional = about the link axis, bending =
across a link that lies along the spin axis (a shaft), rigid = the joint coordinates. A curve's
label is its largest energy share summed over the speeds, numbered by frequency ("flapwise 1").
"""
from __future__ import annotations

import math
from typing import Sequence

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ..drives import ConstantSpeed
from ..errors import ModelError, Problem, unknown_name
from ..model.model import Model
from ..results.campbell_result import KINDS
from ..spec import JOINT_TYPES
from .modes import mac, modes

DEFAULT_ORDERS = (1, 2, 3, 4, 5, 6)
_DEGENERATE = 1e-6     # relative frequency gap below which modes count as degenerate


def constant_speed_drives(model: Model) -> dict[str, int]:
    """{joint name: index into model.p.drives} of the joints whose drive is a constant-speed
    law on an angle (a revolute drive)."""
    out = {}
    pres = list(model.top.prescribed)
    for jt in model.top.joints:
        kinds = JOINT_TYPES[jt.type].coordinates
        for c, (_, unit) in zip(jt.coords, kinds):
            if c in pres and unit == "rad":
                k = pres.index(c)
                if getattr(model.p.drives[k], "law", None) is ConstantSpeed:
                    out[jt.name] = k
    return out


def _spinning_joints(model: Model) -> list:
    """The joints with an angle coordinate (revolute ones): the candidates of a drive."""
    return [jt for jt in model.top.joints
            if any(u == "rad" for _, u in JOINT_TYPES[jt.type].coordinates)]


def _joint_problem(model: Model, drive: str, found: dict) -> Problem | None:
    """The problem with joint `drive` as the diagram's drive (None: fine)."""
    if drive in found:
        return None
    jt = next(j for j in model.top.joints if j.name == drive)
    pres = list(model.top.prescribed)
    driven = [c for c in jt.coords if c in pres]
    fix = f"give joint {drive!r} drive = {{law = \"constant_speed\", speed = ...}}"
    if not driven:
        return Problem("drive", f"joint {drive!r} has no drive (it moves freely): a Campbell "
                       "diagram varies the speed of a constant-speed drive",
                       fix + (f", or name a driven joint: {', '.join(found)}" if found else ""))
    law = getattr(model.p.drives[pres.index(driven[0])], "law", None)
    if law is not ConstantSpeed:
        tag = getattr(law, "model_fields", {}).get("law")
        tag = tag.default if tag is not None else getattr(law, "__name__", "?")
        return Problem("drive", f"joint {drive!r} is driven by the law {tag!r}, not at constant "
                       "speed: a Campbell diagram needs a steady speed", fix)
    return Problem("drive", f"joint {drive!r} is driven along a length, not an angle: a "
                   "Campbell diagram varies a rotation speed", "name a revolute joint's drive")


def _drive_problem(model: Model, drive: str | None) -> Problem | None:
    """The problem with the drive choice (None: fine)."""
    found = constant_speed_drives(model)
    if drive is not None:
        names = [j.name for j in model.top.joints]
        if drive not in names:
            msg, fix = unknown_name("joints", drive, names)
            return Problem("drive", f"{drive!r} {msg}", fix)
        return _joint_problem(model, drive, found)
    if len(found) == 1:
        return None
    if found:
        return Problem("drive", f"the model has {len(found)} constant-speed drives "
                       f"({', '.join(found)}): which one is varied is not clear",
                       "name the joint whose speed the diagram varies: drive = 'JOINT'")
    spin = _spinning_joints(model)
    if len(spin) == 1:                  # the only candidate: say what is wrong with it
        return _joint_problem(model, spin[0].name, found)
    return Problem("drive", "the model has no joint with a constant-speed drive"
                   + (f" (revolute joints: {', '.join(j.name for j in spin)})" if spin else ""),
                   "give the spinning joint drive = {law = \"constant_speed\", speed = ...} "
                   "and name it: drive = 'JOINT'")


def campbell_problems(model: Model, drive: str | None, speeds, n_modes: int = 6,
                      engine_orders=DEFAULT_ORDERS) -> list[Problem]:
    """Every problem of a Campbell diagram's settings for `model` (empty: fine), one
    `Problem` each naming the setting ('drive', 'speeds', 'n_modes', 'engine_orders') and the
    fix. speeds [rad/s]: at least two, finite, ≥ 0, strictly increasing."""
    probs = []
    p = _drive_problem(model, drive)
    if p is not None:
        probs.append(p)
    try:
        s = np.asarray(speeds, dtype=float).ravel()
    except (TypeError, ValueError):
        s = None
    if s is None:
        probs.append(Problem("speeds", f"{speeds!r} is not a list of numbers",
                             "give the speeds [rad/s] as a list, e.g. [0.0, 50.0, 100.0]"))
    elif s.size < 2:
        probs.append(Problem("speeds", f"has {s.size} value(s); a diagram needs at least two",
                             "give two or more speeds [rad/s], e.g. {start = 0.0, stop = "
                             "100.0, count = 21}"))
    elif not np.all(np.isfinite(s)):
        probs.append(Problem("speeds", "has a value that is not finite", "give finite speeds"))
    elif np.any(s < 0):
        probs.append(Problem("speeds", f"has negative values ({s[s < 0][0]:g} rad/s)",
                             "give speeds ≥ 0 (the direction of rotation is the drive's: "
                             "reverse the joint axis instead)"))
    elif np.any(np.diff(s) <= 0):
        k = int(np.nonzero(np.diff(s) <= 0)[0][0])
        probs.append(Problem("speeds", f"are not strictly increasing ({s[k]:g} then "
                             f"{s[k + 1]:g} rad/s)", "sort the speeds and drop repeated ones"))
    if not isinstance(n_modes, (int, np.integer)) or isinstance(n_modes, bool) or n_modes < 1:
        probs.append(Problem("n_modes", f"must be a whole number ≥ 1, got {n_modes!r}",
                             "give the number of curves, e.g. n_modes = 6"))
    elif n_modes > model.top.n_free:
        probs.append(Problem("n_modes", f"{n_modes} is more than the model's "
                             f"{model.top.n_free} free coordinates",
                             f"give n_modes ≤ {model.top.n_free} (or refine the mesh)"))
    try:
        orders = np.asarray(engine_orders, dtype=float).ravel()
        if not np.all(np.isfinite(orders)) or np.any(orders <= 0):
            raise ValueError
    except (TypeError, ValueError):
        probs.append(Problem("engine_orders", f"must be numbers > 0, got {engine_orders!r}",
                             "give the orders k of the lines f = k Ω / 2π, e.g. [1, 2, 3]"))
    return probs


def with_drive_speed(model: Model, index: int, speed: float) -> Model:
    """`model` with the constant-speed drive `index` (into model.p.drives) at `speed` [rad/s]:
    a new parameter value only, so the compiled programs are reused."""
    return eqx.tree_at(lambda m: m.p.drives[index].numbers["speed"], model,
                       jnp.asarray(float(speed), dtype=float))


def _weight(model: Model, res) -> np.ndarray:
    """The mass matrix over the free coordinates at the state of `res` (the loops' reduced M
    mapped back through the constraint null space), the weight of the MAC."""
    ms = 0.5 * (res.M + res.M.T)
    if not model.top.n_constraints:
        return ms
    import scipy.linalg

    from .modes import _gamma
    gam = np.asarray(_gamma(model, jnp.asarray(res.q)))
    nsp = scipy.linalg.null_space(gam[:, np.asarray(model.top.free)])
    return nsp @ ms @ nsp.T


def _align(freq, x, y, w):
    """x (n, m) with the basis of every degenerate cluster of `freq` turned to the
    neighbouring shapes y: the cluster's columns replaced by the projections (W-orthogonal)
    of the |C| columns of y it captures best."""
    x = x.astype(complex)
    f = np.where(np.isfinite(freq), freq, np.inf)
    k = 0
    while k < f.size:
        e = k + 1
        while e < f.size and abs(f[e] - f[k]) <= _DEGENERATE * max(abs(f[k]), 1e-12):
            e += 1
        if e - k > 1 and y is not None:
            b = x[:, k:e]
            coef = np.linalg.solve(b.conj().T @ w @ b, b.conj().T @ w @ y)     # (c, m)
            proj = b @ coef
            captured = np.real(np.einsum("ij,ik,kj->j", proj.conj(), w, proj)) / np.maximum(
                np.real(np.einsum("ij,ik,kj->j", y.conj(), w, y)), 1e-300)
            sel = np.sort(np.argsort(-captured)[:e - k])
            if np.linalg.cond(coef[:, sel]) < 1e8:
                x[:, k:e] = proj[:, sel]
        k = e
    return x


def _spin_axes(model: Model, q, index: int) -> list:
    """Per elastic link, its angular velocity per unit drive speed in its own frame (3,)."""
    from ..kane.kinematics import body_velocity

    top = model.top
    if top.dim == 2:
        return [np.array([0.0, 0.0, 1.0]) for _ in top.links]
    qd = np.zeros(top.n_full)
    qd[top.prescribed[index]] = 1.0
    mo = body_velocity(model.program_entry(), jnp.asarray(q), jnp.asarray(qd))
    rot, omega = np.asarray(mo.frame.R), np.asarray(mo.tw)[:, 3:]
    return [rot[lk.body].T @ omega[lk.body] for lk in top.links]


def energy_shares(model: Model, shape, mass_diag, axes) -> np.ndarray:
    """(len(KINDS),) the kinetic-energy shares of a mode shape (n_full,) per direction (module
    doc), from the mass matrix' diagonal `mass_diag` (n_full,) and the links' spin axes."""
    top = model.top
    x = np.concatenate([np.asarray(shape), [0.0]])
    dm = np.concatenate([np.asarray(mass_diag, dtype=float), [0.0]])
    e = dict.fromkeys(KINDS, 0.0)
    elastic = np.zeros(top.n_full + 1, dtype=bool)
    for lk, a in zip(top.links, axes):
        fam = top.families[lk.family]
        names, d = fam.kernel.dof_names, fam.kernel.dofs_per_node
        nrm = np.linalg.norm(a)
        perp = np.array([0.0, a[1], a[2]]) / max(nrm, 1e-300)
        shaft = nrm < 1e-9 or np.linalg.norm(perp) < 0.1
        ef = perp / max(np.linalg.norm(perp), 1e-300)
        ec = np.array([0.0, -ef[2], ef[1]])
        for k in range(lk.n_nodes):
            idx = {c: fam.node_dofs[d * (lk.node0 + k) + i] for i, c in enumerate(names)}
            elastic[list(idx.values())] = True
            tr = [idx.get(c, top.n_full) for c in ("ux", "uy", "uz")]
            u = x[tr]
            m = np.mean([dm[i] for i in tr if i < top.n_full] or [0.0])
            e["axial"] += m * abs(u[0]) ** 2
            if shaft:
                e["bending"] += m * (abs(u[1]) ** 2 + abs(u[2]) ** 2)
            else:
                e["flapwise"] += m * abs(u[1] * ef[1] + u[2] * ef[2]) ** 2
                e["chordwise"] += m * abs(u[1] * ec[1] + u[2] * ec[2]) ** 2
            if "thx" in idx:
                e["torsional"] += dm[idx["thx"]] * abs(x[idx["thx"]]) ** 2
    rigid = ~elastic[:-1]
    e["rigid"] = float(np.sum(dm[:-1][rigid] * np.abs(x[:-1][rigid]) ** 2))
    v = np.array([e[k] for k in KINDS])
    return v / max(v.sum(), 1e-300)


def _labels(kinds_share: np.ndarray, first_freq: np.ndarray) -> tuple[list, list]:
    """(labels, kinds) of the curves from their shares (n_curves, n_kinds) summed over the
    speeds, numbered per kind in the order of the frequencies at the first speed."""
    kinds = [KINDS[int(np.argmax(s))] for s in kinds_share]
    order = np.argsort(np.where(np.isfinite(first_freq), first_freq, np.inf), kind="stable")
    count: dict[str, int] = {}
    labels = [""] * len(kinds)
    for c in order:
        count[kinds[c]] = count.get(kinds[c], 0) + 1
        labels[c] = f"{kinds[c]} {count[kinds[c]]}"
    return labels, kinds


def campbell(model_or_mechanism, speeds: Sequence[float], *, drive: str | None = None,
             n_modes: int = 6, gyroscopic: bool = True,
             engine_orders: Sequence[float] = DEFAULT_ORDERS, formulation: str = "coupled",
             t: float = 0.0, extra_modes: int | None = None):
    """The Campbell diagram of a rotating system (module doc).

    Args:
        model_or_mechanism: a compiled `Model` or a `Mechanism` (compiled with `formulation`).
        speeds: (n_s,) the drive speeds Ω [rad/s], ≥ 0 and strictly increasing.
        drive: the joint whose constant-speed drive is varied (default: the only one).
        n_modes: the number of curves: the lowest modes at the first speed, each followed.
        gyroscopic: include the Coriolis (and damping) terms; without them K φ = ω² M φ.
        engine_orders: the orders k of the excitation lines f = k Ω / 2π whose crossings with
            the curves are found.
        t: the time [s] of the other drives' state (the steady state is taken at t).
        extra_modes: modes computed beyond n_modes at each speed as candidates of the pairing
            (default max(4, n_modes)); a curve that leaves that window ends (NaN).
    Returns:
        `flexlink.results.campbell_result.CampbellResult`.
    Raises:
        ModelError: one `Problem` per bad setting (`campbell_problems`).
    """
    import scipy.optimize

    from ..results.campbell_result import CampbellResult

    model = model_or_mechanism if isinstance(model_or_mechanism, Model) else \
        model_or_mechanism.compile(formulation=formulation)
    probs = campbell_problems(model, drive, speeds, n_modes, engine_orders)
    if probs:
        raise ModelError(probs)
    found = constant_speed_drives(model)
    drive = drive or next(iter(found))
    index = found[drive]
    s = np.asarray(speeds, dtype=float).ravel()
    n_calc = min(model.top.n_free, n_modes + (max(4, n_modes) if extra_modes is None
                                              else int(extra_modes)))
    free = np.asarray(model.top.free)
    raw = []
    for om in s:
        res = modes(with_drive_speed(model, index, om), t, gyroscopic=gyroscopic,
                    n_modes=n_calc)
        sh = res.complex_shapes if res.complex_shapes is not None else res.shapes
        w = _weight(model, res)
        raw.append((res, np.asarray(sh)[free].astype(complex), w))
    shapes = [r[1] for r in raw]
    for i in reversed(range(s.size)):             # degenerate clusters → the neighbour's basis
        j = i + 1 if i + 1 < s.size else i - 1
        shapes[i] = _align(raw[i][0].frequencies, shapes[i], shapes[j], raw[i][2])
    n_s = s.size
    pick = np.zeros((n_s, n_modes), dtype=int)
    macs = np.ones((n_s, n_modes))
    pick[0] = np.arange(n_modes)
    for i in range(1, n_s):
        m = mac(shapes[i - 1][:, pick[i - 1]], shapes[i], raw[i][2])
        rows, cols = scipy.optimize.linear_sum_assignment(-m)
        pick[i, rows] = cols
        macs[i, rows] = m[rows, cols]

    def take(attr):
        return np.array([np.asarray(getattr(raw[i][0], attr))[pick[i]] for i in range(n_s)])

    axes = _spin_axes(model, raw[-1][0].q, index)
    share = np.zeros((n_modes, len(KINDS)))
    full = np.zeros((n_s, model.top.n_full, n_modes), dtype=complex)
    for i in range(n_s):
        full[i][free] = shapes[i][:, pick[i]]
        dm = np.zeros(model.top.n_full)
        dm[free] = np.diag(raw[i][2])
        for c in range(n_modes):
            share[c] += energy_shares(model, full[i][:, c], dm, axes)
    freq = take("frequencies")
    labels, kinds = _labels(share, freq[0])
    warnings = [f"curve {labels[c]!r}: MAC {macs[i, c]:.2f} between {s[i - 1]:g} and "
                f"{s[i]:g} rad/s (an uncertain pairing: add speeds there)"
                for i in range(1, n_s) for c in range(n_modes) if macs[i, c] < 0.5]
    return CampbellResult(
        speeds=s, frequencies=freq, damped_frequencies=take("damped_frequencies"),
        damping_ratio=take("damping_ratio"), labels=labels, kinds=kinds,
        energy_shares=share / n_s, mac=macs,
        engine_orders=np.asarray(engine_orders, dtype=float).ravel(), drive=drive,
        gyroscopic=bool(gyroscopic), shapes=full, mode_index=pick,
        equilibrium=[r[0].equilibrium for r in raw], warnings=warnings,
        model_name=model.top.name)


def speeds_from(spec) -> np.ndarray:
    """The speeds [rad/s] of a list, or of a {start, stop, count} table (count values from
    start to stop, both included)."""
    if isinstance(spec, dict):
        return np.linspace(float(spec["start"]), float(spec["stop"]), int(spec["count"]))
    return np.asarray(spec, dtype=float).ravel()


def rpm(speed: float) -> float:
    """A speed [rad/s] in revolutions per minute."""
    return speed * 60.0 / (2.0 * math.pi)
