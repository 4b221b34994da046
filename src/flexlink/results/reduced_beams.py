"""Results of reduced beam links: the full beam's outputs recovered from the shape amplitudes.

A reduced beam link's own family has one "element" over its root, interface and modal nodes,
so it has no section results of its own. Its results-file variables are made instead on the
full (unreduced) beam: the nodal displacement field u = Φ q (`flexlink.results.reduced_outputs`)
and its rates are put on the full model's coordinates (the other coordinates, joints and other
links, keep their names), and that state's results (`flexlink.results.dataset.to_dataset` of
the full model) give every variable of the link exactly as an unreduced link has them: nodal
displacements (``<link>_tip_axial``, ``_transverse``, ...), section forces and fibre stresses,
the stress envelope, the ground positions of its nodes (so it is drawn as the deformed beam).
They replace the reduced link's per-node variables; its shape amplitudes stay in ``q`` (named
``<link>.shapeJ``).
"""
from __future__ import annotations

import numpy as np


def reduced_beam_links(model) -> list:
    """The `LinkTop`s of the model's reduced beam (not meshed) links."""
    return [lt for lt in model.top.links if getattr(lt, "full_nodes", 0)
            and not getattr(lt, "meshed", False)]


def _full_mechanism(mechanism, names):
    from ..spec import Mechanism
    out = Mechanism(mechanism.name, gravity=mechanism.gravity)
    for it in mechanism.items:
        out.add(it.model_copy(update={"reduction": None}) if it.name in names else it)
    return out


def full_states(model, full, x_hist, names):
    """The states x_hist (n_s, n_full) of `model` (coordinates, speeds or accelerations) on
    the coordinates of `full`, the same mechanism with the links `names` unreduced: each
    coordinate by name, a reduced link's nodal coordinates from u = Φ x."""
    from ..elements.family import FAMILIES
    from .reduced_outputs import recovered_displacements
    x_hist = np.atleast_2d(np.asarray(x_hist, dtype=float))
    index = {n: i for i, n in enumerate(model.top.coord_names)}
    out = np.zeros((x_hist.shape[0], full.top.n_full))
    fields = {n: np.asarray(recovered_displacements(model, x_hist, n)) for n in names}
    comps = {lt.name: FAMILIES[full.top.families[lt.family].name].dof_names
             for lt in full.top.links if lt.name in names}
    for j, cname in enumerate(full.top.coord_names):
        link, _, rest = cname.partition(".node")
        if link in fields and rest:
            k, _, comp = rest.partition(".")
            out[:, j] = fields[link][:, int(k), comps[link].index(comp)]
        else:
            out[:, j] = x_hist[:, index[cname]]
    return out


def with_full_beams(ds, sol, mechanism, stresses: bool = True):
    """The results Dataset `ds` of `sol` with each reduced beam link's variables replaced by
    those of the full beam at the recovered state (module doc); `ds` unchanged without
    reduced beam links or without the `mechanism`."""
    links = reduced_beam_links(sol.model)
    if not links or mechanism is None:
        return ds
    from .dataset import to_dataset
    from .solution import Solution
    names = {lt.name for lt in links}
    fm = _full_mechanism(mechanism, names)
    full = fm.compile(formulation=sol.model.top.formulation)
    x = [full_states(sol.model, full, a, names) for a in (sol.q, sol.qd, sol.qdd)]
    twin = Solution(model=full, t=np.asarray(sol.t), q=x[0], qd=x[1], qdd=x[2],
                    lam=np.zeros((len(sol.t), full.top.n_constraints)),
                    newton_iterations=np.asarray(sol.newton_iterations), steps=sol.steps,
                    dt=sol.dt)
    fd = to_dataset(twin, fm, stresses=stresses, loads=False)

    items = [it.name for it in mechanism.items]

    def own(v, name):                # a variable of link `name` (not of an item "name_...")
        return v.startswith(f"{name}_") and not any(
            v.startswith(f"{o}_") for o in items if o != name and o.startswith(f"{name}_"))

    for name in sorted(names):
        drop = [v for v in ds.data_vars if own(v, name)]
        ds = ds.drop_vars(drop + [c for c in ds.coords if own(c, name)])
        ds = ds.assign({v: fd[v] for v in fd.data_vars if own(v, name)})
    return ds
