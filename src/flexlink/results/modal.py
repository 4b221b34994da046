"""Modes as results: a modes file (xarray Dataset over `mode`) and a mode as a motion to draw.

`modes_dataset` writes one row per mode (frequencies, ζ, the undamped ω₀ of the same mode) and
its shape in full coordinates and, per elastic link, in the link's nodal outputs; the state it
was linearized about and what that state is (attribute ``equilibrium``).

`mode_solution` turns mode k into a `Solution`, q(t) = q_eq + a sin(ω t) φ_k over one period,
so every reader of results (snapshots, animations, the HTML page, VTU) draws it as it draws a
run.
"""
from __future__ import annotations

import math

import numpy as np

from .._version import __version__
from .solution import Solution


def _links_length(model) -> float:
    out = 0.0
    for lt in model.top.links:
        x = np.asarray(model.p.node_pos[lt.family])[lt.node0:lt.node0 + lt.n_nodes, 0]
        out = max(out, float(x[-1] - x[0]))
    return out or 1.0


def modes_dataset(res, model, *, model_file: str | None = None):
    """The `ModalResult` `res` of `model` as an xarray Dataset.

    Dimensions ``mode`` (1, 2, ...), ``coordinate`` and ``<link>_node``. Variables:
    ``natural_frequency`` [rad/s], ``frequency`` [Hz], ``damping_ratio`` [1],
    ``damped_frequency`` [rad/s], ``undamped_frequency`` [rad/s], ``omega_squared`` [rad2/s2],
    ``mode_shape`` (mode, coordinate; mass-normalized undamped shapes), ``q_equilibrium``,
    ``qd_equilibrium``, ``qdd_equilibrium`` (coordinate: the state linearized about) and per elastic link ``<link>_mode_<output>`` (mode, node: the shape's nodal
    axial, transverse, rotation... in the link frame). Attributes: ``equilibrium``,
    ``gyroscopic``, provenance."""
    import xarray as xr

    top = model.top
    n = res.n_modes
    modes_ax = np.arange(1, n + 1)
    coords = {"mode": ("mode", modes_ax, {"long_name": "mode number (by natural frequency)"}),
              "coordinate": ("coordinate", np.asarray(top.coord_names, dtype=str),
                             {"long_name": "model coordinate name"})}
    w = np.asarray(res.frequencies, dtype=float)

    def var(v, long, units, dims=("mode",)):
        return (dims, np.asarray(v, dtype=float), {"long_name": long, "units": units})

    data = {
        "natural_frequency": var(w, "natural frequency ω (NaN: unstable)", "rad/s"),
        "frequency": var(w / (2 * math.pi), "natural frequency f = ω / 2π", "Hz"),
        "damping_ratio": var(res.damping_ratio, "damping ratio ζ (> 1: overdamped)", "1"),
        "damped_frequency": var(res.damped_frequencies, "damped frequency ω_d", "rad/s"),
        "undamped_frequency": var(res.undamped_frequencies, "undamped frequency ω₀ of the same "
                                  "mode (K φ = ω₀² M φ; NaN: ω₀² < 0)", "rad/s"),
        "omega_squared": var(res.omega_squared, "ω₀² of K φ = ω₀² M φ", "rad2/s2"),
        "mode_shape": var(res.shapes.T, "undamped mode shape φ (mass-normalized, φᵀ M φ = 1)",
                          "m/kg^0.5 or rad/(kg^0.5 m)", ("mode", "coordinate")),
        "q_equilibrium": var(res.q, "the state linearized about", "rad or m", ("coordinate",)),
    }
    for name, v, long, unit in (("qd_equilibrium", res.qd, "the speeds of the state "
                                 "linearized about", "rad/s or m/s"),
                                ("qdd_equilibrium", res.qdd, "the accelerations of the state "
                                 "linearized about", "rad/s2 or m/s2")):
        if v is not None:
            data[name] = var(v, long, unit, ("coordinate",))
    qz = np.concatenate([res.shapes, np.zeros((1, n))], axis=0)     # slot n_full: fixed (0)
    for lt in top.links:
        fam = top.families[lt.family]
        dofs = np.asarray(fam.node_dofs).reshape(fam.n_nodes, -1)[lt.node0:lt.node0 + lt.n_nodes]
        node = f"{lt.name}_node"
        coords[node] = (node, np.arange(lt.n_nodes), {"long_name": f"node of {lt.name}"})
        for j, (out, unit) in enumerate(zip(fam.kernel.dof_outputs, fam.kernel.dof_units)):
            data[f"{lt.name}_mode_{out}"] = var(qz[dofs[:, j]].T, f"{out} of the mode shape "
                                                f"at the nodes of {lt.name} (link frame)",
                                                f"{unit}/kg^0.5", ("mode", node))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({"title": f"flexlink modes of {top.name}", "analysis": "modes",
                     "equilibrium": res.equilibrium, "gyroscopic": int(res.gyroscopic),
                     "flexlink": __version__, "model_file": str(model_file or "")})
    return ds


def mode_solution(res, model, k: int, *, amplitude: float | None = None, periods: float = 1.0,
                  samples: int = 41) -> Solution:
    """Mode k (0-based row of `res`) as a motion q(t) = q_eq + a sin(ω t) φ_k over `periods`
    periods (one period of 1 s for a zero or imaginary frequency), at `samples` times.

    amplitude a: default such that the largest displacement component of the shape is 5 % of
    the longest elastic link (of 1 m without links). Returns a `Solution` for the readers of
    results (`flexlink.results.dataset.to_dataset`, then snapshots and animations)."""
    if not 0 <= k < res.n_modes:
        raise ValueError(f"mode {k + 1} does not exist: the result has modes 1..{res.n_modes}")
    phi = np.asarray(res.shapes[:, k])
    peak = float(np.max(np.abs(phi))) or 1.0
    a = 0.05 * _links_length(model) / peak if amplitude is None else float(amplitude)
    w = float(res.frequencies[k])
    period = 2 * math.pi / w if w > 0 and math.isfinite(w) else 1.0
    t = np.linspace(0.0, periods * period, samples)
    om = 2 * math.pi / period
    q = res.q[None, :] + a * np.sin(om * t)[:, None] * phi[None, :]
    qd = a * om * np.cos(om * t)[:, None] * phi[None, :]
    qdd = -a * om**2 * np.sin(om * t)[:, None] * phi[None, :]
    nc = model.top.n_constraints
    return Solution(model=model, t=t, q=q, qd=qd, qdd=qdd, lam=np.zeros((t.size, nc)),
                    newton_iterations=np.zeros(t.size - 1, dtype=int), steps=t.size - 1,
                    dt=float(t[1] - t[0]) if t.size > 1 else 1.0,
                    extra={"mode": k + 1, "amplitude": a})
