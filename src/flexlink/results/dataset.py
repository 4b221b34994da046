"""A Solution as a self-describing xarray Dataset (units, long names, provenance).

Dimensions: ``time``, ``coordinate`` (the model's coordinates), ``pose`` (x, y, angle),
``constraint`` (loop-closing constraint rows), per elastic link ``<link>_node`` and
``<link>_element``, per rigid body ``<body>_point`` (frame origin, centre of mass, named points).

Variables (every one has ``units`` and ``long_name``):
- ``q``, ``qd``, ``qdd`` (time, coordinate);
- per joint with a coordinate: ``<joint>_angle`` (revolute, rad) or ``<joint>_position``
  (prismatic, m), ``<joint>_speed``, ``<joint>_acceleration``; driven joints also
  ``<joint>_drive_force`` (the torque [N m] or force [N] the drive applies) and
  ``<joint>_drive_power`` [W]; every joint load's ``<name>_torque``/``_force`` and every force
  element's length, rate and force (`flexlink.results.load_outputs.load_histories`);
  every joint's reaction ``<joint>_reaction_force_x``/``_y`` [N] (ground frame) and
  ``<joint>_reaction_moment`` [N m] (about the child attachment point), the load its parent
  side exerts on its child side; with a sliding axis also ``_reaction_force_axial``/``_normal``
  (`flexlink.results.reactions`);
- per elastic link: ``<link>_axial``, ``<link>_transverse``, ``<link>_rotation`` (time, node)
  in the link frame; ``<link>_x``, ``<link>_y`` ground positions of the nodes;
  ``<link>_tip_axial``, ``<link>_tip_transverse`` (time); ``<link>_pose`` (time, pose);
  and, with stresses, the section forces of `flexlink.results.stresses`; the headline scalars
  ``<link>_peak_fibre_stress`` and ``<link>_peak_deflection`` with where and when
  (`flexlink.results.headline`); a meshed link also its mesh, nodal displacement and stress
  fields and von Mises envelope (`flexlink.results.mesh_fields`);
- per rigid body: ``<body>_pose`` (time, pose), ``<body>_points_x``/``_y`` (time, point);
- ``constraint_multipliers`` (time, constraint), ``newton_iterations`` (time);
- where the energy balance was evaluated, its terms (`energy_histories`) [J];
- the drawing geometry of `flexlink.results.drawing` (the chain of bodies and their placements,
  the links' node frames and centre lines, rigid-body outlines, joint types, places and axes),
  from which pictures magnify the deformation without the model.

A spatial (dim = 3) rigid model's file has the same joint, drive, load, energy, multiplier and
Newton variables (quaternion joints as ``<joint>_quaternion`` (time, quaternion) with its rate,
acceleration and the relative ``<joint>_angular_velocity``), no ``pose``, the reactions as
``<joint>_reaction_force_x``/``_y``/``_z`` and ``_reaction_moment_x``/``_y``/``_z``
(`flexlink.results.spatial_reactions`), and per rigid body its frame
(``<body>_position`` (time, axis) [m], ``<body>_rotation`` (time, axis, body_axis),
``<body>_quaternion``), velocities and ``<body>_points_x``/``_y``/``_z`` [m], and the spatial
drawing geometry: `flexlink.results.spatial_outputs` lists them; attribute ``dim`` = 3. A
model with visuals adds their triangles (`flexlink.results.visual_outputs`).

Attributes of a transient result also hold ``initial``, the state the run started from
("undeformed", "static" or "steady"), and its initial (assembled) state: for every joint
variable above, ``initial_<joint>_angle`` / ``initial_<joint>_position`` and
``initial_<joint>_speed`` (the value at the first time, in that variable's units: rad, m,
rad/s, m/s).

Attributes: provenance (versions, model file and its hash, integrator settings), and the
validity monitors' ``warnings`` (a JSON list) and ``energy_balance`` (JSON figures).
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ..programs import stored
from .._version import __version__
from ..kane.kinematics import body_frame_list, nodal_vectors, parent_attachment, stack
from ..spec import JOINT_TYPES, RigidBody
from .drawing import drawing_variables, mesh_outline_variables
from .headline import headline_variables
from .load_outputs import load_histories
from .reactions import reaction_histories
from . import spatial_outputs as so
from .solution import StaticSolution
from .spatial_reactions import spatial_reaction_histories
from .visual_outputs import visual_variables
from .stresses import link_stresses, stress_variables
from .mesh_fields import mesh_variables, reduced_meshed_links
from .reduced_beams import with_full_beams
from .solid_fields import solid_variables


def _as_solution(sol):
    if isinstance(sol, StaticSolution):
        return sol.as_solution(), "static"
    return sol, "transient"


@stored("result_geometry", states=("q_hist",))
def _geometry(model, q_hist):
    """Per saved state: body poses (n_b, 3) (x, y, accumulated angle), per element family the
    nodal coordinates (n_nodes_f, dofs) and the link-frame positions of the deformed nodes
    (n_nodes_f, d), and the ground positions of the joints' parent attachments (n_j, d)."""
    def one(q):
        nodes = nodal_vectors(model, q)
        frames = body_frame_list(model, q, nodes)
        fr = stack(frames) if frames else None
        poses = (jnp.concatenate([fr.p, fr.angle[:, None]], axis=1) if fr is not None
                 else jnp.zeros((0, 3)))
        npos = tuple(jax.vmap(lambda x, u, ft=ft: ft.kernel.node_frame(x, u).p)(
            model.p.node_pos[f], nodes[f]) for f, ft in enumerate(model.top.families))
        joints = (jnp.stack([parent_attachment(model, frames, nodes, j).p
                             for j in range(len(model.top.joints))])
                  if model.top.joints else jnp.zeros((0, model.top.dim)))
        return poses, nodes, npos, joints

    return jax.vmap(one)(q_hist)


@stored("result_link_nodes", states=("q_hist",))
def _link_nodes(model, q_hist):
    """Per saved state and element family: the nodal coordinates (n_nodes_f, dofs) and the
    link-frame positions of the deformed nodes (n_nodes_f, d) (spatial models; the planar
    ones take them from `_geometry`)."""
    def one(q):
        nodes = nodal_vectors(model, q)
        npos = tuple(jax.vmap(lambda x, u, ft=ft: ft.kernel.node_frame(x, u).p)(
            model.p.node_pos[f], nodes[f]) for f, ft in enumerate(model.top.families))
        return nodes, npos

    return jax.vmap(one)(q_hist)


def _rigid_points(mechanism, model, poses):
    """{body: (point names, (n_s, n_p, 2))} ground positions of frame origin, com, points."""
    out = {}
    if mechanism is None:
        return out
    for b in mechanism.of_type(RigidBody):
        try:
            bi = model.names.body(b.name)
        except KeyError:
            continue
        names = ["origin", "com"] + list(b.points)
        pts = np.asarray([(0.0, 0.0), tuple(b.com)] + [tuple(v) for v in b.points.values()])
        pose = poses[:, bi]                                    # (n_s, 3)
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        x = pose[:, None, 0] + c[:, None] * pts[None, :, 0] - s[:, None] * pts[None, :, 1]
        y = pose[:, None, 1] + s[:, None] * pts[None, :, 0] + c[:, None] * pts[None, :, 1]
        out[b.name] = (names, np.stack([x, y], axis=-1))
    return out


def energy_histories(sol, t) -> dict:
    """name → (values (n_t,) [J], long name) of the energy terms of a run whose energy balance
    was evaluated (`flexlink.results.energy_balance`; {} otherwise). The terms satisfy

        E − E(0) = work_drives + work_loads − energy_damping − energy_numerical_dissipation
                   + energy_balance_error,   E = energy_kinetic + energy_strain + energy_potential,

    where the remainder of the balance is split into the integrator's numerical dissipation
    (at ρ∞ < 1, the energy it removed: max(0, −remainder)) and the balance error (the rest; at
    ρ∞ = 1 all of the remainder)."""
    bal = getattr(sol, "energy_balance", None)
    if bal is None or np.shape(bal.t) != np.shape(t):
        return {}
    rem = np.asarray(bal.remainder)
    num = np.maximum(0.0, -rem) if bal.numerically_damped else np.zeros_like(rem)
    return {
        "energy_kinetic": (bal.kinetic, "kinetic energy T"),
        "energy_strain": (bal.strain, "strain energy U of the elastic links"),
        "energy_potential": (bal.potential, "gravity potential energy V"),
        "work_drives": (bal.work_drives, "work done by the drives since the start"),
        "work_loads": (bal.work_loads, "work done by joint loads, point loads and force "
                       "elements since the start"),
        "energy_damping": (bal.dissipation, "energy dissipated by the links' Rayleigh "
                           "damping since the start"),
        "energy_numerical_dissipation": (num, "energy removed by the integrator's numerical "
                                         f"damping (rho_inf = {bal.rho_inf}) since the start"),
        "energy_balance_error": (rem + num, "energy balance error: E − E(0) − work + "
                                 "dissipation not explained by any term (the time "
                                 "discretization error)"),
    }


def validity_attrs(sol) -> dict:
    """The validity monitors' findings as results-file attributes: ``warnings`` (a JSON list
    of the `ValidityWarning` fields; "[]" when none) and, when evaluated, ``energy_balance``
    (JSON of `EnergyBalance.summary`)."""
    found = getattr(sol, "warnings", None) or []
    out = {"warnings": json.dumps([w.as_dict() for w in found])}
    bal = getattr(sol, "energy_balance", None)
    if bal is not None:
        out["energy_balance"] = json.dumps(bal.summary())
    return out


def file_sha256(path) -> str:
    """sha256 of a file's bytes (provenance)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def to_dataset(solution, mechanism=None, *, model_file=None, model_sha256=None,
               model_toml: str | None = None, stresses: bool = True,
               analysis: str | None = None, loads: bool = True):
    """Convert a `Solution` (or a `StaticSolution`: one time) of a planar or spatial model
    to an `xarray.Dataset` (module doc; spatial models without joint reactions).

    Args:
        solution: the analysis result.
        mechanism: the `Mechanism` the model came from (needed for rigid-body drawing points and
            fibre stresses; the items' section data A, I, c).
        model_file: path of the model file (provenance); model_sha256: its hash (computed from
            the file when not given); model_toml: the model as model-file text (stored as the
            attribute ``model_toml``; `flexlink.io.model_file.dumps_model`).
        stresses: add the section forces and fibre stresses of every elastic link.
        analysis: name for the `analysis` attribute (default 'transient' or 'static').
        loads: add the joint loads', force elements' and joints' reaction histories (off for
            states that are not a solution of the equations of motion, e.g. a drawn mode).
    """
    import xarray as xr

    sol, kind = _as_solution(solution)
    model = sol.model
    top = model.top
    space = top.dim == 3
    t = np.asarray(sol.t, dtype=float)
    q = jnp.asarray(sol.q)
    if space:
        geo = jax.tree_util.tree_map(np.asarray, so.spatial_geometry(model, q,
                                                                      jnp.asarray(sol.qd)))
        quat = {c for jt in top.joints for c in so.quaternion_coords(jt)}
        nodes, npos = (jax.tree_util.tree_map(np.asarray, _link_nodes(model, q))
                       if top.links else ((), ()))
    else:
        poses, nodes, npos, jplaces = jax.tree_util.tree_map(np.asarray, _geometry(model, q))
        quat = set()
    dv = {}

    def da(v, dims, units, long, **extra):
        return xr.DataArray(np.asarray(v), dims=dims,
                            attrs={"units": units, "long_name": long, **extra})

    coords = {"time": ("time", t, {"units": "s", "long_name": "time"}),
              "coordinate": ("coordinate", np.asarray(top.coord_names, dtype=str),
                             {"long_name": "model coordinate name"})}
    if space:
        coords.update(so.spatial_coords())
    else:
        coords["pose"] = ("pose", np.asarray(["x", "y", "angle"]),
                          {"long_name": "pose component (x [m], y [m], angle [rad])"})
    u = " or 1 (quaternion)" if quat else ""
    dv["q"] = da(sol.q, ("time", "coordinate"), "rad or m" + u,
                 "coordinates (joint coordinates, then elastic nodal coordinates)")
    dv["qd"] = da(sol.qd, ("time", "coordinate"), "rad/s or m/s" + u.replace("1", "1/s"),
                  "speeds")
    dv["qdd"] = da(sol.qdd, ("time", "coordinate"), "rad/s2 or m/s2" + u.replace("1", "1/s2"),
                   "accelerations")

    initial = {}      # the assembled joint coordinates and speeds at the first time
    for jt in top.joints:
        kinds = JOINT_TYPES[jt.type].coordinates
        for c, (what, u) in zip(jt.coords, kinds):
            if c in quat:
                continue
            speed = f"{jt.name}_{'speed' if len(kinds) == 1 else what + '_speed'}"
            dv[f"{jt.name}_{what}"] = da(sol.q[:, c], ("time",), u, f"{what} of joint {jt.name}")
            dv[speed] = da(sol.qd[:, c], ("time",), f"{u}/s", f"{what} speed of joint {jt.name}")
            if t.size:
                initial[f"initial_{jt.name}_{what}"] = float(sol.q[0, c])
                initial[f"initial_{speed}"] = float(sol.qd[0, c])
            dv[f"{jt.name}_{'acceleration' if len(kinds) == 1 else what + '_acceleration'}"] = da(
                sol.qdd[:, c], ("time",), f"{u}/s2", f"{what} acceleration of joint {jt.name}")
            if c in top.prescribed:
                rev = what == "angle"
                tau = np.asarray(sol.drive_force(jt.name))
                dv[f"{jt.name}_drive_force"] = da(tau, ("time",), "N m" if rev else "N",
                                                  f"{'torque' if rev else 'force'} applied by "
                                                  f"the drive of joint {jt.name}")
                dv[f"{jt.name}_drive_power"] = da(tau * np.asarray(sol.qd[:, c]), ("time",),
                                                  "W", f"power delivered by the drive of "
                                                  f"joint {jt.name}")
    if space:
        jdv, jinit = so.joint_variables(top, sol, da)
        dv.update(jdv)
        initial.update(jinit)
    for name, (v, u, long) in (load_histories(model, t, q, jnp.asarray(sol.qd)).items()
                               if loads else ()):
        dv[name] = da(v, ("time",), u, long)
    for name, (v, long) in energy_histories(sol, t).items():
        dv[name] = da(v, ("time",), "J", long)
    reactions = spatial_reaction_histories if space else reaction_histories
    for name, (v, u, long) in (reactions(model, t, q, jnp.asarray(sol.qd), jnp.asarray(sol.qdd),
                                         jnp.asarray(sol.lam)).items() if loads else ()):
        dv[name] = da(v, ("time",), u, long)

    for lt in top.links:
        fam = top.families[lt.family].kernel
        node = f"{lt.name}_node"
        sl = slice(lt.node0, lt.node0 + lt.n_nodes)
        nd = nodes[lt.family][:, sl]
        x0 = np.asarray(model.p.node_pos[lt.family])[sl]
        coords[node] = (node, np.arange(lt.n_nodes), {"long_name": f"node of {lt.name} "
                                                      "(0 = root)"})
        coords[f"{lt.name}_x0"] = (node, x0[:, 0], {"units": "m", "long_name":
                                                    f"undeformed position along {lt.name}"})
        coords[f"{lt.name}_element"] = (f"{lt.name}_element", np.arange(lt.n_elem),
                                        {"long_name": f"element of {lt.name}"})
        ref = f"link frame ({lt.reference} reference)"
        for k, (out, unit, long) in enumerate(zip(fam.dof_outputs, fam.dof_units,
                                                  fam.dof_long_names)):
            dv[f"{lt.name}_{out}"] = da(nd[:, :, k], ("time", node), unit,
                                        f"{long} of {lt.name} nodes, {ref}")
            if out in ("axial", "transverse", "transverse_y", "transverse_z", "twist"):
                what = "twist" if out == "twist" else "displacement"
                dv[f"{lt.name}_tip_{out}"] = da(nd[:, -1, k], ("time",), unit,
                                                f"{out.replace('_', ' ')} tip {what} of "
                                                f"{lt.name}, {ref}")
        sp = npos[lt.family][:, sl]
        if space:           # ground positions p + R s of the deformed nodes
            rb, pb = geo[0][:, lt.body], geo[1][:, lt.body]
            g = pb[:, None, :] + np.einsum("tij,tnj->tni", rb, sp)
            for k, ax in enumerate("xyz"):
                dv[f"{lt.name}_{ax}"] = da(g[..., k], ("time", node), "m",
                                           f"ground {ax} of the {lt.name} nodes")
            continue
        pose = poses[:, lt.body]
        dv[f"{lt.name}_pose"] = da(pose, ("time", "pose"), "m, m, rad",
                                   f"ground pose of the link frame of {lt.name}")
        sx, sy = sp[..., 0], sp[..., 1]
        c_, s_ = np.cos(pose[:, 2:3]), np.sin(pose[:, 2:3])
        dv[f"{lt.name}_x"] = da(pose[:, 0:1] + c_ * sx - s_ * sy, ("time", node), "m",
                                f"ground x of the {lt.name} nodes")
        dv[f"{lt.name}_y"] = da(pose[:, 1:2] + s_ * sx + c_ * sy, ("time", node), "m",
                                f"ground y of the {lt.name} nodes")

    if space:
        for part in (so.body_variables(model, mechanism, geo, da),
                     so.drawing_variables(model, geo, da) if top.bodies else ({}, {}),
                     visual_variables(model, mechanism, da)):
            coords.update(part[0])
            dv.update(part[1])
    for name, (pnames, xy) in (_rigid_points(mechanism, model, poses).items() if not space
                               else ()):
        pd = f"{name}_point"
        coords[pd] = (pd, np.asarray(pnames, dtype=str), {"long_name": f"point of {name}"})
        dv[f"{name}_pose"] = da(poses[:, model.names.body(name)], ("time", "pose"), "m, m, rad",
                                f"ground pose of the frame of {name}")
        dv[f"{name}_points_x"] = da(xy[..., 0], ("time", pd), "m", f"ground x of {name} points")
        dv[f"{name}_points_y"] = da(xy[..., 1], ("time", pd), "m", f"ground y of {name} points")

    # joint places for drawing (ground positions of the parent attachments)
    if top.joints and not space:
        coords["joint"] = ("joint", np.asarray([jt.name for jt in top.joints], dtype=str),
                           {"long_name": "joint name"})
        dv["joint_x"] = da(jplaces[..., 0], ("time", "joint"), "m", "ground x of joints")
        dv["joint_y"] = da(jplaces[..., 1], ("time", "joint"), "m", "ground y of joints")

    if top.bodies and not space:
        dcoords, dvars = drawing_variables(model, q)
        coords.update(dcoords)
        dv.update(dvars)

    if top.n_constraints:
        coords["constraint"] = ("constraint", np.arange(top.n_constraints),
                                {"long_name": "loop-closing constraint row"})
        dv["constraint_multipliers"] = da(sol.lam, ("time", "constraint"), "N or N m",
                                          "constraint multipliers (reaction forces/torques)")
    its = np.zeros(t.size)
    its[1:1 + np.asarray(sol.newton_iterations).size] = np.asarray(sol.newton_iterations)
    dv["newton_iterations"] = da(its, ("time",), "1", "Newton iterations since the previous save")

    if stresses and top.links:
        dv.update(stress_variables(link_stresses(model, q, mechanism), t))
    if top.links and space:         # solid meshed links: their cells, stress fields
        scoords, svars = solid_variables(model, q, t, stresses, mechanism)
        coords.update(scoords)
        dv.update(svars)
    if top.links and not space:     # meshed links: their mesh, fields and envelope
        mcoords, mvars = mesh_variables(model, q, t, stresses, mechanism)
        coords.update(mcoords)
        dv.update(mvars)
        for lt, _ in reduced_meshed_links(model, mechanism):    # drawn as their mesh
            dv.update(mesh_outline_variables(lt.name, mvars[f"{lt.name}_mesh_cells"], np.stack(
                [mcoords[f"{lt.name}_mesh_{a}0"][1] for a in "xy"], -1),
                mvars[f"{lt.name}_mesh_displacement"].values))

    ds = with_full_beams(xr.Dataset(dv, coords=coords), sol, mechanism, stresses)
    ds = ds.assign(headline_variables(ds, [lt.name for lt in top.links]))  # results.headline
    integ = sol.integrator
    attrs = {
        "title": f"flexlink results of {top.name}",
        "model_name": top.name,
        "analysis": analysis or kind,
        "formulation": top.formulation,
        "flexlink_version": __version__,
        "jax_version": jax.__version__,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "dt": float(sol.dt), "steps": int(sol.steps),
        "completed": int(sol.code == 0 and sol.failure is None),
        "failure": str(sol.failure) if sol.failure is not None else "",
        "n_constraints": int(top.n_constraints),
        "links": ", ".join(lt.name for lt in top.links),
        "rigid_bodies": ", ".join(b.name for b in top.bodies if b.kind == "rigid"),
        "Conventions": "SI units; link-frame displacements per the link's reference",
    }
    if space:
        attrs.update(dim=3, Conventions="SI units; ground frame z up as the model's "
                     "gravity says; rotation matrices: column k is the body's k axis in ground; "
                     "quaternions (w, x, y, z)")
    if kind == "transient":
        attrs["initial"] = getattr(sol, "initial", "undeformed")   # simulate(..., initial=)
        attrs.update(initial)
    if integ is not None:
        for k in ("rho_inf", "atol", "rtol", "max_iter", "modified", "max_halvings"):
            if hasattr(integ, k):
                v = getattr(integ, k)
                attrs[f"integrator_{k}"] = int(v) if isinstance(v, bool) else v
        attrs["integrator"] = "generalized-alpha"
    if model_file is not None:
        attrs["model_file"] = str(model_file)
        try:
            attrs["model_file_sha256"] = model_sha256 or file_sha256(model_file)
        except OSError:
            attrs["model_file_sha256"] = model_sha256 or ""
    elif model_sha256:
        attrs["model_file_sha256"] = model_sha256
    if model_toml:
        attrs["model_toml"] = model_toml
    attrs.update(validity_attrs(sol))
    ds.attrs.update(attrs)
    return ds
