"""Section forces and fibre stresses along the elastic links.

Per link, at every saved time:
- axial force N [N] and membrane strain ε̄ [-] per element (the element-averaged Green–Lagrange
  strain of the beam element, constant along the element);
- bending moment M = EI κ [N m] and curvature κ [1/m] at the element ends, and at the nodes
  (mean of the two elements meeting there);
- shear force V = dM/dx [N] per element;
- fibre stress σ = N/A ∓ M c/I [Pa] at the nodes on the +c side (``sigma_top``, y = +c of the
  link frame) and the −c side (``sigma_bottom``); needs A, I (or E with EA, EI) and
  `fibre_distance` c of the link, else it is left out;
- the envelope of |σ| over time: its peak value, where (x, node) and when.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..elements.beam2d import section_resultants
from ..kane.kinematics import nodal_vector


@dataclass
class LinkStresses:
    """Section resultants of one link over time (n_s saved times, n_e elements, n_e+1 nodes)."""

    link: str
    x_nodes: np.ndarray          # (n_e+1,) undeformed position along the link [m]
    x_mid: np.ndarray            # (n_e,) element midpoints [m]
    N: np.ndarray                # (n_s, n_e) axial force [N]
    strain: np.ndarray           # (n_s, n_e) membrane strain [-]
    V: np.ndarray                # (n_s, n_e) shear force dM/dx [N]
    M_ends: np.ndarray           # (n_s, n_e, 2) bending moment at the element ends [N m]
    M: np.ndarray                # (n_s, n_e+1) bending moment at the nodes [N m]
    curvature: np.ndarray        # (n_s, n_e+1) curvature at the nodes [1/m]
    N_nodes: np.ndarray          # (n_s, n_e+1) axial force at the nodes [N]
    sigma_top: np.ndarray | None = None      # (n_s, n_e+1) [Pa] at y = +c
    sigma_bottom: np.ndarray | None = None   # (n_s, n_e+1) [Pa] at y = −c
    section: dict = field(default_factory=dict)   # A, I, c used

    def envelope(self, t=None) -> dict | None:
        """Peak |σ| over time and nodes: {'sigma_max', 'node', 'x', 'time_index', 'time',
        'side'} (None without fibre stresses)."""
        if self.sigma_top is None:
            return None
        both = np.stack([np.abs(self.sigma_top), np.abs(self.sigma_bottom)])
        side, it, k = np.unravel_index(int(np.argmax(both)), both.shape)
        return {"sigma_max": float(both[side, it, k]), "node": int(k),
                "x": float(self.x_nodes[k]), "time_index": int(it),
                "time": None if t is None else float(np.asarray(t)[it]),
                "side": "top (+c)" if side == 0 else "bottom (-c)"}


def section_properties(link) -> dict:
    """A [m²], I [m⁴], c [m] of an `ElasticLink` (None where not determinable)."""
    a = link.area() if link.area() is not None else (
        link.EA / link.E if link.EA is not None and link.E else None)
    i = link.second_moment() if link.second_moment() is not None else (
        link.EI / link.E if link.EI is not None and link.E else None)
    return {"A": a, "I": i, "c": link.fibre()}


@eqx.filter_jit
def _element_resultants(model, q_hist):
    geometric = model.top.formulation != "linear"
    dofs = model.top.elem_dof_array()

    def at_q(q):
        ue = nodal_vector(model, q).reshape(-1)[dofs]          # (n_e, 6)

        def one(elem, u):
            n0, m0, e0, k0 = section_resultants(elem, u, 0.0, geometric=geometric)
            _, m1, _, k1 = section_resultants(elem, u, 1.0, geometric=geometric)
            return n0, e0, jnp.stack([m0, m1]), jnp.stack([k0, k1])

        return jax.vmap(one)(model.p.elements, ue)

    return jax.vmap(at_q)(q_hist)


def _nodal(ends):
    """(n_s, n_e, 2) end values → (n_s, n_e+1) node values (mean where two elements meet)."""
    n_s, n_e, _ = ends.shape
    out = np.zeros((n_s, n_e + 1))
    cnt = np.zeros(n_e + 1)
    out[:, :-1] += ends[:, :, 0]
    out[:, 1:] += ends[:, :, 1]
    cnt[:-1] += 1
    cnt[1:] += 1
    return out / cnt


def link_stresses(model, q_hist, mechanism=None) -> dict[str, LinkStresses]:
    """Section resultants of every elastic link for coordinates q_hist (n_s, n_full).

    mechanism: the `Mechanism` the model was compiled from (for A, I and c of the fibre
    stresses; without it only N, M, V, ε, κ are computed).
    """
    q_hist = jnp.atleast_2d(jnp.asarray(q_hist, dtype=float))
    if not model.top.links:
        return {}
    n, eps, m_ends, k_ends = (np.asarray(x) for x in _element_resultants(model, q_hist))
    lengths = np.asarray(model.p.elements.length)
    origin = np.asarray(model.p.elements.origin)
    out = {}
    for lt in model.top.links:
        sl = slice(lt.elem0, lt.elem0 + lt.n_elem)
        le = lengths[sl]
        x0 = origin[sl, 0]
        x_nodes = np.concatenate([x0, [x0[-1] + le[-1]]])
        me = m_ends[:, sl]
        ne = n[:, sl]
        n_nodes = _nodal(np.repeat(ne[:, :, None], 2, axis=2))
        res = LinkStresses(lt.name, x_nodes, x0 + le / 2, ne, eps[:, sl],
                           (me[:, :, 1] - me[:, :, 0]) / le, me, _nodal(me),
                           _nodal(k_ends[:, sl]), n_nodes)
        if mechanism is not None:
            try:
                sec = section_properties(mechanism.item(lt.name))
            except KeyError:
                sec = {"A": None, "I": None, "c": None}
            res.section = sec
            if None not in sec.values():
                bend = res.M * sec["c"] / sec["I"]
                res.sigma_top = res.N_nodes / sec["A"] - bend
                res.sigma_bottom = res.N_nodes / sec["A"] + bend
        out[lt.name] = res
    return out


def stress_variables(stresses: dict[str, LinkStresses], t) -> dict:
    """xarray variables (name → DataArray) of the stresses, for `to_dataset`."""
    import xarray as xr

    out = {}
    for name, s in stresses.items():
        node, elem = f"{name}_node", f"{name}_element"

        def da(v, dims, units, long):
            return xr.DataArray(v, dims=dims, attrs={"units": units, "long_name": long})

        out[f"{name}_axial_force"] = da(s.N, ("time", elem), "N",
                                        f"axial force N per element of {name}")
        out[f"{name}_axial_strain"] = da(s.strain, ("time", elem), "1",
                                         f"membrane (axial) strain per element of {name}")
        out[f"{name}_shear_force"] = da(s.V, ("time", elem), "N",
                                        f"shear force dM/dx per element of {name}")
        out[f"{name}_bending_moment"] = da(s.M, ("time", node), "N m",
                                           f"bending moment M = EI kappa at the nodes of {name}")
        out[f"{name}_curvature"] = da(s.curvature, ("time", node), "1/m",
                                      f"curvature at the nodes of {name}")
        if s.sigma_top is not None:
            out[f"{name}_sigma_top"] = da(s.sigma_top, ("time", node), "Pa",
                                          f"fibre stress N/A - M c/I at y = +c of {name}")
            out[f"{name}_sigma_bottom"] = da(s.sigma_bottom, ("time", node), "Pa",
                                             f"fibre stress N/A + M c/I at y = -c of {name}")
            env = s.envelope(t)
            peak = np.maximum(np.abs(s.sigma_top), np.abs(s.sigma_bottom)).max(axis=0)
            v = da(peak, (node,), "Pa", f"envelope of |fibre stress| over time of {name}")
            v.attrs.update({"peak": env["sigma_max"], "peak_x": env["x"],
                            "peak_node": env["node"], "peak_time": env["time"],
                            "peak_side": env["side"]})
            out[f"{name}_sigma_envelope"] = v
    return out
