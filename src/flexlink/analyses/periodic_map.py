"""The period map of a periodically driven mechanism, and its monodromy (for `periodic`).

The shooting unknowns are x = (q_I, q̇_I): the independent coordinates I after the constraint
reduction (the elastic coordinates and the free joint coordinates that the loops do not make
dependent, `initial_state.dependent_coordinates`) and their speeds. From x at t0 the full
start state of the integrator is rebuilt (`start_state`):

* positions: q_I = x, the drives at t0, the dependent joint coordinates q_D from g(q) = 0 by
  Newton from a template configuration (the first guess: it fixes the loops' assembly
  branch), made differentiable in x by one implicit-function correction with the matrix
  held, q_D ← q_D − Γ_D⁻¹ g(q) (as `start_derivative.assembly_correction` does);
* speeds: q̇_D from Γ(q) q̇ = 0 (eq of the velocity constraint, differentiable);
* consistent accelerations and multipliers q̈, λ from [[M, Γᵀ], [Γ, 0]] (`initial_state`),
  the generalized-α pseudo-acceleration a = q̈_free;
* plus the *offsets* d = (d_q̇, d_q̈, d_a) of the integrator's own state from that consistent
  state, measured at the end of the last period run (`end_offsets`): d_q̇ = q̇_N − q̇_D(q_N,
  q̇_I,N) on the dependent speeds (the index-3 integrator satisfies Γ q̇ = 0 only to O(h²)),
  d_q̈ = q̈_N − its consistent value, d_a = a_N − q̈_N,free (the pseudo-acceleration lags the
  acceleration for ρ∞ < 1). They are held constant in the derivative.

One period of N steps from that state is one run of the stepping core
(`flexlink.integrators.loop.trajectory`, the `ImplicitAdjoint` strategy with the exact step
matrix, as `sensitivity.differentiable_trajectory` in forward mode); P(x) = x_N, and the
monodromy Φ = ∂P/∂x (2n_I × 2n_I) by `jax.jacfwd` through that run: the derivative of the
discrete solution, exact to the Newton tolerance. Map, monodromy and end offsets are one
compiled program (`map_and_monodromy`), reused by every Newton iteration of the shooting.

`discrete_monodromy_at` differentiates the same period with respect to the integrator's whole
discrete state z = (q_free, q̇_free, q̈_free, a) instead (4 n_free columns): its extra
eigenvalues are the integrator's algorithmic multipliers (Floquet analysis).
"""
from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..integrators.adjoint import ImplicitAdjoint
from ..integrators.loop import trajectory
from ..integrators.state import State, initial_state
from ..kane.constraints import constraints
from ..kane.equations import with_prescribed
from ..model.derived import with_derived
from ..model.model import Model

__all__ = ["Reduction", "Offsets", "start_state", "end_offsets", "map_and_monodromy",
           "discrete_monodromy_at", "zero_offsets"]

_NEWTON_STEPS = 8     # Newton iterations of g(q) = 0 in q_D (quadratic: 2–3 from a close q)


class Reduction(NamedTuple):
    """The constraint reduction (static, hashable): independent (I) and dependent (D)
    coordinates, indices into q_full."""

    independent: tuple
    dependent: tuple


class Offsets(NamedTuple):
    """The integrator's state less its consistent state (module doc): qd (n_full,) [m/s,
    rad/s] (nonzero on the dependent speeds only), qdd (n_full,) [m/s², rad/s²], a (n_free,)
    the pseudo-acceleration less q̈_free."""

    qd: jax.Array
    qdd: jax.Array
    a: jax.Array


def zero_offsets(model: Model) -> Offsets:
    """No offsets: the consistent start of a fresh run."""
    n, nf = len(model.p.q0), len(model.top.free)
    return Offsets(jnp.zeros(n), jnp.zeros(n), jnp.zeros(nf))


def _solve(g_dep, b):
    """Γ_D⁻¹ b (least squares where Γ_D is not square)."""
    if g_dep.shape[0] == g_dep.shape[1]:
        return jnp.linalg.solve(g_dep, b)
    return jnp.linalg.pinv(g_dep) @ b


def _dep_jacobian(model: Model, q, dep):
    return jax.jacfwd(lambda d: constraints(model, q.at[dep].add(d)))(jnp.zeros(dep.size))


def consistent_speeds(model: Model, q, qd, red: Reduction):
    """q̇ with its dependent entries from Γ(q) q̇ = 0 (the others as given)."""
    dep = np.asarray(red.dependent, dtype=np.int32)
    if dep.size == 0:
        return qd
    qd = qd.at[dep].set(0.0)
    g_qd = jax.jvp(lambda y: constraints(model, y), (q,), (qd,))[1]
    return qd.at[dep].set(-_solve(_dep_jacobian(model, q, dep), g_qd))


def consistent_positions(model: Model, q, red: Reduction):
    """(q with q_D solving g(q) = 0 from its given q_D, differentiable in the other entries by
    one implicit-function correction; max |g| after the Newton iterations)."""
    dep = np.asarray(red.dependent, dtype=np.int32)
    if dep.size == 0:
        return q, jnp.asarray(0.0)
    sg = jax.lax.stop_gradient

    def newton(_, y):
        return y.at[dep].add(-_solve(_dep_jacobian(model, y, dep), constraints(model, y)))

    q_star = jax.lax.fori_loop(0, _NEWTON_STEPS, newton, sg(q))
    q = q.at[dep].set(q_star[dep])
    jac = sg(_dep_jacobian(model, q_star, dep))
    q = q.at[dep].add(-_solve(jac, constraints(model, q)))
    return q, jnp.max(jnp.abs(constraints(model, sg(q))), initial=0.0)


def start_state(model: Model, t0, x, template, offsets: Offsets, red: Reduction):
    """The integrator's `State` at t0 from the shooting unknowns x = (q_I, q̇_I) (module doc),
    and the max |g| of its loops. template (n_full,): the configuration whose dependent
    coordinates start the Newton of g(q) = 0."""
    ind = np.asarray(red.independent, dtype=np.int32)
    n = ind.size
    free = np.asarray(model.top.free, dtype=np.int32)
    t0 = jnp.asarray(t0, dtype=float)
    q = template.at[ind].set(x[:n])
    qd = jnp.zeros_like(template).at[ind].set(x[n:])
    q, qd, _ = with_prescribed(model, t0, q, qd, jnp.zeros_like(q))
    q, gap = consistent_positions(model, q, red)
    qd = consistent_speeds(model, q, qd, red)
    st = initial_state(model, t0, q, qd)
    qdd = st.qdd + offsets.qdd
    return State(st.t, q, qd + offsets.qd, qdd, qdd[free] + offsets.a, st.lam,
                 jnp.zeros_like(st.rate)), gap


def end_offsets(model: Model, st: State, red: Reduction) -> Offsets:
    """The offsets (module doc) of the integrator's state `st` from the consistent state with
    its own positions and independent speeds (no derivatives)."""
    sg = jax.lax.stop_gradient
    st = jax.tree_util.tree_map(sg, st)
    free = np.asarray(model.top.free, dtype=np.int32)
    qd = consistent_speeds(model, st.q, st.qd, red)
    cons = initial_state(model, st.t, st.q, qd)
    return Offsets(st.qd - qd, st.qdd - cons.qdd, st.a - st.qdd[free])


def _period(model: Model, integ, st0: State, dt, n_steps: int, save_every: int):
    lock_check = model.top.n_constraints > 0 and model.top.joint_lock_check
    return trajectory(model, integ, st0, dt, n_steps, save_every=save_every,
                      lock_check=lock_check, adjoint=ImplicitAdjoint("direct"))


@eqx.filter_jit
def map_and_monodromy(model: Model, integ, x, template, offsets: Offsets, t0, dt,
                      n_steps: int, save_every: int, red: Reduction):
    """One period from the shooting unknowns x (module doc). Returns (P(x) (2n_I,), Φ = ∂P/∂x
    (2n_I, 2n_I), the end `Offsets`, the saved states (t, q, q̇, q̈, λ) of the period (the
    start first), the run's result code, max |g| of the rebuilt start)."""
    model = with_derived(model)
    ind = np.asarray(red.independent, dtype=np.int32)

    def run(x):
        st0, gap = start_state(model, t0, x, template, offsets, red)
        carry, out = _period(model, integ, st0, dt, n_steps, save_every)
        x_end = jnp.concatenate([carry.st.q[ind], carry.st.qd[ind]])
        return x_end, (x_end, carry, out, gap)

    jac, (x_end, carry, out, gap) = jax.jacfwd(run, has_aux=True)(x)
    return x_end, jac, end_offsets(model, carry.st, red), out, carry.code, gap


@eqx.filter_jit
def discrete_monodromy_at(model: Model, integ, x, template, offsets: Offsets, t0, dt,
                          n_steps: int, red: Reduction):
    """∂z_N/∂z_0 (4 n_free, 4 n_free) of one period over the integrator's discrete state
    z = (q_free, q̇_free, q̈_free, a) at the start `start_state(x, offsets)` (module doc), and
    the run's result code."""
    model = with_derived(model)
    free = np.asarray(model.top.free, dtype=np.int32)
    st0, _ = start_state(model, t0, x, template, offsets, red)

    def pack(st):
        return jnp.concatenate([st.q[free], st.qd[free], st.qdd[free], st.a])

    def run(z):
        q, qd, qdd, a = jnp.split(z, 4)
        st = st0._replace(q=st0.q.at[free].set(q), qd=st0.qd.at[free].set(qd),
                          qdd=st0.qdd.at[free].set(qdd), a=a)
        carry, _ = _period(model, integ, st, dt, n_steps, n_steps)
        return pack(carry.st), carry.code

    jac, code = jax.jacfwd(run, has_aux=True)(pack(st0))
    return jac, code
