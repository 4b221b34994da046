"""The compiled model: an equinox Module of static topology and traced jax arrays."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import equinox as eqx
import jax
import numpy as np

from ..elements.beam2d import BeamElements2D
from ..elements.rigid import RigidBodies


@dataclass(frozen=True)
class BodyTop:
    """A body in tree order. kind: 'rigid' | 'link'; index into the rigid bodies or links;
    joint: index of the tree joint that places it."""

    name: str
    kind: str
    index: int
    joint: int


@dataclass(frozen=True)
class LinkTop:
    """An elastic link: its body (pose) index, first global node, node count, first element."""

    name: str
    body: int
    node0: int
    n_nodes: int
    elem0: int
    n_elem: int
    reference: str


@dataclass(frozen=True)
class JointTop:
    """A joint. type: 'revolute' | 'prismatic' | 'clamp' | 'slider'.
    parent_body / child_body: pose indices (−1 = ground); parent_node / child_node: global node
    index when the joint sits on an elastic link node (−1 otherwise); coord: index of its
    coordinate in q_full (−1: none); cut: loop-closing joint (constraint equations)."""

    name: str
    type: str
    parent_body: int
    parent_node: int
    child_body: int
    child_node: int
    coord: int
    cut: bool


@dataclass(frozen=True)
class LoadTop:
    """Static part of loads: joint loads (coord, fn, has_target) and point loads."""

    joint_coords: tuple[int, ...]
    joint_fns: tuple[Callable | None, ...]
    joint_has_target: tuple[bool, ...]
    point_body: tuple[int, ...]
    point_node: tuple[int, ...]
    point_fns: tuple[Callable | None, ...]
    point_follower: tuple[bool, ...]


@dataclass(frozen=True)
class Topology:
    """Everything about a model that fixes the shape of the computation (hashable, static)."""

    name: str
    formulation: str
    n_full: int
    free: tuple[int, ...]
    prescribed: tuple[int, ...]
    coord_names: tuple[str, ...]
    bodies: tuple[BodyTop, ...]
    links: tuple[LinkTop, ...]
    joints: tuple[JointTop, ...]
    tree_joints: tuple[int, ...]
    cut_joints: tuple[int, ...]
    n_constraints: int
    n_nodes: int
    node_dofs: tuple[int, ...]
    elem_nodes: tuple[tuple[int, int], ...]
    elem_body: tuple[int, ...]
    loads: LoadTop

    @property
    def n_free(self) -> int:
        return len(self.free)

    def node_dof_array(self) -> np.ndarray:
        return np.asarray(self.node_dofs, dtype=np.int32)

    def elem_dof_array(self) -> np.ndarray:
        """(n_e, 6) indices into the stacked nodal vector (3 per node)."""
        en = np.asarray(self.elem_nodes, dtype=np.int32).reshape(-1, 2)
        return np.concatenate([3 * en[:, :1] + np.arange(3), 3 * en[:, 1:] + np.arange(3)], axis=1)


class Params(eqx.Module):
    """Traced parameters (all float arrays: sweeps never recompile, gradients are exact)."""

    elements: BeamElements2D
    rigid: RigidBodies
    node_pos: jax.Array          # (n_nodes, 2) link-frame node positions [m]
    parent_frame: jax.Array      # (n_j, 3) parent attachment pose offset (x, y, angle)
    child_frame: jax.Array       # (n_j, 3) child attachment pose (x, y, angle)
    axis: jax.Array              # (n_j,) prismatic/slider axis angle [rad]
    joint_angle: jax.Array       # (n_j,) clamp / prismatic constant relative angle [rad]
    drives: tuple                # one drive per prescribed coordinate (order of Topology.prescribed)
    gravity: jax.Array           # (2,) [m/s²]
    q0: jax.Array                # (n_full,) initial coordinates
    qd0: jax.Array               # (n_full,) initial speeds
    jl_stiffness: jax.Array
    jl_damping: jax.Array
    jl_rest: jax.Array
    jl_kp: jax.Array
    jl_kd: jax.Array
    jl_targets: tuple
    pl_force: jax.Array          # (n_pl, 2) [N]
    pl_point: jax.Array          # (n_pl, 2) body-frame point [m] (rigid bodies / ground)
    section_c: jax.Array         # (n_e,) extreme fibre distance [m] (nan if unknown)
    section_A: jax.Array         # (n_e,) section area [m²] (nan if unknown)
    section_I: jax.Array         # (n_e,) second moment of area [m⁴] (nan if unknown)


class Model(eqx.Module):
    """A compiled mechanism: `top` (static Topology) + `p` (traced Params).

    Build with `Mechanism.compile()`; pass to the analyses (`simulate`, `solve_static`, `modes`).
    """

    top: Topology = eqx.field(static=True)
    p: Params
    names: Any = eqx.field(static=True)   # NameIndex: names → indices for outputs

    @property
    def formulation(self) -> str:
        return self.top.formulation
