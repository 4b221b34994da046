"""Exact derivatives of results with respect to named parameters, forward and reverse mode.

    sens = flexlink.sensitivity(
        mech, ["rod.diameter", "rod.E"],
        lambda s: s.peak(s.fibre_stress("rod")),        # a scalar of the traced solution
        t_end=0.05, dt=1e-5, mode="reverse")
    sens.value, sens.gradient["rod.diameter"]

How: every time step solves F(x; x_n, p) = 0 by Newton (the generalized-α step of `simulate`,
run on values without derivatives: modified Newton, the matrix kept across iterations and steps
while it contracts). Derivatives then follow from the implicit function theorem at the
converged x*: the step returns x = x* − S⁻¹ F(x*; x_n, p) with S the exact iteration matrix
∂F/∂x at x* held constant. Its value is x* (one more Newton correction), its derivative is
dx = −S⁻¹ (∂F/∂p dp + ∂F/∂x_n dx_n): the discrete adjoint, exact for the discrete solution to
the Newton tolerance. S⁻¹ is applied matrix-free (products with S by linearization of F) by
GMRES preconditioned with the factorization of the current Newton matrix
(derivative_solver='iterative'), or by factoring the exact S at every step ('direct'). Reverse
mode recomputes each step's linearization in the backward pass (`jax.checkpoint`), keeping only
x* and the Newton matrix's factorization per step.
"""
from __future__ import annotations

from dataclasses import dataclass
import functools
from typing import Callable, Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl
from jax.ad_checkpoint import checkpoint_name
import numpy as np

from ..errors import ModelError, Problem, SimulationError
from ..integrators.generalized_alpha import (NON_FINITE, NOT_CONVERGED, OK, GeneralizedAlpha,
                                             initial_state, step_equations, with_prescribed)
from ..kane.constraints import constraint_jacobian, constraints
from ..kane.kinematics import nodal_vector
from ..model.model import Model
from ..model.names import parse_node
from ..parameters import parameter_function
from ..spec import Mechanism
from .simulate import _check_settings
from ..runtime import release_programs_if_needed, register_program_cache


class TracedSolution(eqx.Module):
    """A transient solution as jax arrays, for responses that are differentiated.

    Attributes: t (n_s,) [s]; q, qd, qdd (n_s, n_full); lam (n_s, n_c); code: 0 if every step
    converged. Methods give named outputs as jax arrays (differentiable).
    """

    model: Model
    t: jax.Array
    q: jax.Array
    qd: jax.Array
    qdd: jax.Array
    lam: jax.Array
    code: jax.Array

    def joint(self, name: str):
        """(coordinate, speed) of joint `name` over time [rad or m, /s]."""
        c = self.model.top.joints[self.model.names.joint(name)].coord
        if c < 0:
            raise KeyError(f"joint {name!r} has no coordinate")
        return self.q[:, c], self.qd[:, c]

    def node_displacement(self, link: str, at: str = "tip"):
        """Link-frame elastic coordinates (u_x, u_y, θ) of a node, (n_s, 3) [m, m, rad]."""
        lk = self.model.top.links[self.model.names.link(link)]
        k = parse_node(at, lk.n_elem)
        if k is None:
            raise KeyError(f"{at!r} is not a node of link {link!r}")
        return jax.vmap(lambda q: nodal_vector(self.model, q))(self.q)[:, lk.node0 + k]

    def _stress_parts(self, link: str):
        """(N/A, M c/I) at the nodes of `link`, each (n_s, n_nodes) [Pa] (node values are the
        mean of the element ends meeting there, as in `flexlink.results.stresses`)."""
        from ..elements.beam2d import section_resultants

        lk = self.model.top.links[self.model.names.link(link)]
        sl = slice(lk.elem0, lk.elem0 + lk.n_elem)
        p = self.model.p
        a, i, c = p.section_A[sl], p.section_I[sl], p.section_c[sl]
        elems = jax.tree_util.tree_map(lambda x: x[sl], p.elements)
        dofs = self.model.top.elem_dof_array()[sl]
        geometric = self.model.top.formulation != "linear"
        count = jnp.zeros(lk.n_elem + 1).at[:-1].add(1.0).at[1:].add(1.0)

        def at_q(q):
            ue = nodal_vector(self.model, q).reshape(-1)[dofs]

            def one(el, u, aa, ii, cc):
                out = []
                for xi in (0.0, 1.0):
                    n, m, _, _ = section_resultants(el, u, xi, geometric=geometric)
                    out.append(jnp.stack([n / aa, m * cc / ii]))
                return jnp.stack(out)                      # (2 ends, 2 parts)

            ends = jax.vmap(one)(elems, ue, a, i, c)      # (n_e, 2, 2)
            nodes = jnp.zeros((lk.n_elem + 1, 2)).at[:-1].add(ends[:, 0]).at[1:].add(ends[:, 1])
            return nodes / count[:, None]

        parts = jax.vmap(at_q)(self.q)
        return parts[..., 0], parts[..., 1]

    def fibre_stress(self, link: str):
        """Fibre stress σ = N/A ∓ M c/I [Pa] at the nodes of `link`, (n_s, n_nodes, 2) for the
        +c and −c sides (as `flexlink.results.stresses`). Needs the link's A, I (or E) and
        fibre distance c (or its diameter)."""
        axial, bending = self._stress_parts(link)
        return jnp.stack([axial - bending, axial + bending], axis=-1)

    def bending_stress(self, link: str):
        """Bending part M c / I [Pa] of the fibre stress at the nodes of `link`, (n_s, n_nodes)."""
        return self._stress_parts(link)[1]

    @staticmethod
    def peak(x):
        """max |x| over all entries (a peak response)."""
        return jnp.max(jnp.abs(x))


def _assembly_correction(model: Model, t0, q_star, qd_star):
    """Closed loops: positions and speeds assembled at q*, q̇* (concrete, from
    `assembly.assemble`) made differentiable in the parameters by one least-squares Newton
    correction on the free joint coordinates with the constraint Jacobian held constant."""
    from .assembly import joint_block

    jb = joint_block(model)
    if model.top.n_constraints == 0 or jb.size == 0:
        return q_star, qd_star
    t0 = jnp.asarray(t0, dtype=float)
    q, qd, _ = with_prescribed(model, t0, q_star, qd_star, jnp.zeros_like(q_star))
    pinv = jnp.linalg.pinv(jax.lax.stop_gradient(constraint_jacobian(model, q)[:, jb]))
    q = q.at[jb].add(-pinv @ constraints(model, q))
    qd = qd.at[jb].add(-pinv @ (constraint_jacobian(model, q) @ qd))
    return q, qd


DERIVATIVE_SOLVERS = ("iterative", "direct")


def _krylov_solve(eq_values, x_star, lu, b, *, tol: float = 1e-10, check: float = 1e-6):
    """y = S⁻¹ b, S = ∂F/∂x at x* exactly (matrix-free, by `jax.linearize` of the step's
    residual on values without derivatives), as a `lax.custom_linear_solve` (linear in b,
    transposable for reverse mode). Solved by GMRES preconditioned with the factorization `lu`
    of the latest Newton iteration matrix (an older S, so a few Krylov iterations suffice); the
    transposed system likewise with luᵀ. A solve whose preconditioned residual (≈ the error
    in y) stays above `check`·|y| returns NaN (the run then reports a non-finite gradient),
    never a wrong derivative."""
    from jax.scipy.sparse.linalg import gmres

    _, matvec = jax.linearize(lambda x: eq_values.evaluate(x, False)[0], x_star)
    n = x_star.size

    def krylov(trans):
        def solve(mv, rhs):
            pre = lambda r: jsl.lu_solve(lu, r, trans=trans)          # noqa: E731
            y, _ = gmres(mv, rhs, x0=pre(rhs), M=pre, tol=tol, atol=0.0,
                         restart=min(n, 30), maxiter=max(2, -(-n // 30) + 1),
                         solve_method="incremental")
            err = jnp.linalg.norm(pre(rhs - mv(y)))
            return jnp.where(err <= check * jnp.linalg.norm(y) + 1e-300, y, jnp.nan)
        return solve

    return jax.lax.custom_linear_solve(matvec, b, krylov(0), krylov(1))


@functools.partial(jax.custom_jvp, nondiff_argnums=(0,))
def _implicit_solution(integ, model, st, h, x_star, lu):
    """The converged step unknowns x* (values), with the derivative of the implicit function
    F(x; x_n, p) = 0 at x*: dx = −S⁻¹ (∂F/∂p dp + ∂F/∂x_n dx_n) (module doc)."""
    return x_star


@_implicit_solution.defjvp
def _implicit_solution_jvp(integ, primals, tangents):
    model, st, h, x_star, lu = primals
    d_model, d_st, d_h, _, _ = tangents
    sg = jax.lax.stop_gradient
    x_star, lu = sg(x_star), sg(lu)

    def residual_at_x_star(m, s, hh):
        return step_equations(m, integ, s, hh).evaluate(x_star, False)[0]

    _, db = jax.jvp(residual_at_x_star, (model, st, h), (d_model, d_st, d_h))
    eq_values = step_equations(sg(model), integ, sg(st), sg(h))
    return x_star, -_krylov_solve(eq_values, x_star, lu, db)


def differentiable_trajectory(model: Model, dt: float, n_steps: int, *,
                              integrator: GeneralizedAlpha | None = None, t0: float = 0.0,
                              q0=None, qd0=None, save_every: int = 1,
                              derivative_solver: str = "iterative") -> TracedSolution:
    """A transient run as a pure jax function, differentiable in forward and reverse mode
    through every parameter inside `model.p` (module doc). q0, qd0: full initial state (for
    closed loops an assembled one, see `sensitivity`); save_every: keep every k-th step.

    derivative_solver: how each step's linearized system S dx = −∂F is solved for the
    derivatives. 'iterative' (default): Newton runs as in `simulate` (modified Newton, the
    matrix kept while it contracts) and the derivative system is solved matrix-free by GMRES
    with that matrix as preconditioner. 'direct': every step ends with one Newton iteration
    with the exact matrix at the solution, whose factorization gives the derivatives (more
    matrix work per step; the reference for the iterative one)."""
    if derivative_solver not in DERIVATIVE_SOLVERS:
        raise ModelError([Problem("sensitivity", f"derivative_solver must be one of "
                                  f"{DERIVATIVE_SOLVERS}, got {derivative_solver!r}",
                                  "choose 'iterative' or 'direct'")])
    integ = integrator or GeneralizedAlpha()
    free = np.asarray(model.top.free, dtype=np.int32)
    nx = free.size + model.top.n_constraints
    exact_last = derivative_solver == "direct" or nx == 0   # nothing to iterate on
    h = jnp.asarray(dt, dtype=float)
    q0 = model.p.q0 if q0 is None else q0
    qd0 = model.p.qd0 if qd0 is None else qd0
    st0 = initial_state(model, jnp.asarray(t0, dtype=float), q0, qd0)
    sg = jax.lax.stop_gradient

    def newton(eq, lu):
        """Modified Newton on values without derivatives, starting from the factorization `lu`
        of the previous step (refreshed when the contraction is slow); once converged, one
        last iteration: with the exact matrix at the solution ('direct'), or with the current
        matrix ('iterative'). Returns x*, the factorization of the matrix last used (for the
        derivative, and the next step) and a result code."""
        nf = free.size

        def body(c):
            x, lu, it, conv, dprev, stale, _ = c
            refresh = (stale | conv) if exact_last else stale   # conv: the last iteration

            def fresh(x):
                res, s_mat = eq.evaluate(x, True)
                return res, jsl.lu_factor(s_mat)

            res, lu = jax.lax.cond(refresh, fresh, lambda x: (eq.evaluate(x, False)[0], lu), x)
            dx = -jsl.lu_solve(lu, res)
            x = x + dx
            q_new = eq.q_pred + eq.cK * x[:nf]
            err = jnp.max(jnp.abs(eq.cK * dx[:nf]) / (integ.atol + integ.rtol * jnp.abs(q_new)),
                          initial=0.0)
            if model.top.n_constraints:
                err = jnp.maximum(err, jnp.max(jnp.abs(eq.cK * res[nf:])) / integ.atol)
            dnorm = jnp.linalg.norm(dx)
            finite = jnp.all(jnp.isfinite(x))
            conv_now = (err <= 1.0) & finite
            # one iteration after convergence: 'direct' with the exact matrix at the solution,
            # 'iterative' with the current one (a cheap polish of the values)
            done = conv | ~finite
            return (x, lu, it + 1, conv_now, dnorm, dnorm > integ.contraction * dprev, done)

        init = (eq.x0, lu, 0, jnp.asarray(False), jnp.asarray(jnp.inf), ~jnp.any(lu[0] != 0),
                jnp.asarray(False))
        x, lu, it, conv, _, _, done = jax.lax.while_loop(
            lambda c: (~c[6]) & (c[2] < 2 * integ.max_iter), body, init)
        finite = jnp.all(jnp.isfinite(x))
        code = jnp.where(~finite, NON_FINITE, jnp.where(done, OK, NOT_CONVERGED))
        return x, lu, code

    def step(carry, _):
        st, lu, code = carry
        x_star, lu, cd = newton(step_equations(sg(model), integ, sg(st), h), sg(lu))
        x_star = checkpoint_name(x_star, "x_star")
        lu = checkpoint_name(lu, "lu")
        eq = step_equations(model, integ, st, h)                # with derivatives
        if exact_last:
            x = x_star - jsl.lu_solve(lu, eq.evaluate(x_star, False)[0])
        else:
            x = _implicit_solution(integ, model, st, h, x_star, lu)
        return (eq.finish(x), lu, jnp.maximum(code, cd)), None

    policy = jax.checkpoint_policies.save_only_these_names("x_star", "lu")
    step = jax.checkpoint(step, policy=policy)

    def block(carry, _):
        carry, _ = jax.lax.scan(step, carry, None, length=save_every)
        s = carry[0]
        return carry, (s.t, s.q, s.qd, s.qdd, s.lam)

    lu0 = (jnp.zeros((nx, nx)), jnp.zeros(nx, dtype=jnp.int32))
    (st, _, code), out = jax.lax.scan(block, (st0, lu0, jnp.asarray(OK)), None,
                                      length=n_steps // save_every)
    cat = [jnp.concatenate([first[None], o]) for first, o in
           zip((st0.t, st0.q, st0.qd, st0.qdd, st0.lam), out)]
    return TracedSolution(model, *cat, code)


_COMPILED: dict = {}
register_program_cache(_COMPILED.clear)


@dataclass
class SensitivityResult:
    """value: the response; gradient: {parameter path: d value / d parameter};
    parameters: {path: the value it was taken at}; mode: 'forward' | 'reverse'."""

    value: float
    gradient: dict[str, float]
    parameters: dict[str, float]
    mode: str

    def __repr__(self):
        g = ", ".join(f"d/d{k} = {v:.6g}" for k, v in self.gradient.items())
        return f"SensitivityResult(value={self.value:.6g}, {g}, mode={self.mode!r})"


def sensitivity(mechanism: Mechanism, parameters: Sequence[str],
                response: Callable, *, analysis: str = "transient", t_end: float | None = None,
                dt: float | None = None, mode: str = "reverse", formulation: str = "coupled",
                integrator: GeneralizedAlpha | None = None, t0: float = 0.0,
                save_every: int = 1, q=None, t: float = 0.0,
                derivative_solver: str | None = None) -> SensitivityResult:
    """The value of a scalar `response` and its exact derivatives with respect to the named
    `parameters` (paths as in `flexlink.parameters`, e.g. 'rod.diameter').

    analysis='transient' (needs t_end, dt): response(TracedSolution) → scalar, e.g.
        ``lambda s: s.peak(s.node_displacement("rod", "mid")[:, 1])``.
    analysis='modes': response(ω [rad/s] of the undamped modes K x = ω² M x, ascending,
        linearized at time t about q — default: the static (steady) equilibrium from
        `solve_static`, itself differentiated) → scalar, e.g. ``lambda w: w[0]``; open chains
        only.
    mode: 'reverse' (one backward pass for all parameters) or 'forward' (one pass per
        parameter); both exact to the Newton tolerance.
    derivative_solver: 'iterative' or 'direct', how each time step's linearized system is
        solved for the derivatives (`differentiable_trajectory`); default: 'iterative' in
        reverse mode, 'direct' in forward mode (the faster of the two in each, measured in
        benchmarks/gradient_cost.py).
    Returns a `SensitivityResult`. Raises `SimulationError` if a step did not converge, and
    `ModelError` for unknown or non-differentiable parameters.
    """
    release_programs_if_needed()
    params = list(parameters)
    fn, model = parameter_function(mechanism, params, formulation)
    from .. import parameters as _p
    x0 = jnp.asarray([_p.get_parameter(mechanism, p) for p in params], dtype=float)
    if mode not in ("forward", "reverse"):
        raise ModelError([Problem("sensitivity", f"mode must be 'forward' or 'reverse', got "
                                  f"{mode!r}", "choose one of those")])

    if analysis == "transient":
        if t_end is None or dt is None:
            raise ModelError([Problem("sensitivity", "a transient response needs t_end and dt",
                                      "give t_end=… and dt=… in s")])
        _check_settings(t0, t_end, dt, save_every)
        n_steps = int(round((t_end - t0) / dt))
        n_steps -= n_steps % save_every
        q_star, qd_star = model.p.q0, model.p.qd0
        if model.top.n_constraints:
            from .assembly import assemble
            q_star, qd_star = (jnp.asarray(v) for v in assemble(model, t0, q_star, qd_star))
        aux = (jnp.asarray(q_star), jnp.asarray(qd_star))
        if derivative_solver is None:
            derivative_solver = "iterative" if mode == "reverse" else "direct"
        if derivative_solver not in DERIVATIVE_SOLVERS:
            raise ModelError([Problem("sensitivity", f"derivative_solver must be one of "
                                      f"{DERIVATIVE_SOLVERS}, got {derivative_solver!r}",
                                      "choose 'iterative' or 'direct'")])
        key = (t_end, dt, t0, save_every, integrator, derivative_solver)

        def objective(x, aux):
            q_star, qd_star = aux
            m = Model(top=model.top, p=fn(x), names=model.names)
            q0, qd0 = _assembly_correction(m, t0, q_star, qd_star)
            sol = differentiable_trajectory(m, dt, n_steps, integrator=integrator, t0=t0,
                                            q0=q0, qd0=qd0, save_every=save_every,
                                            derivative_solver=derivative_solver)
            return response(sol), sol.code
    elif analysis == "modes":
        if model.top.n_constraints:
            raise ModelError([Problem("sensitivity", "frequency sensitivities are built for "
                                      "open chains only", "cut no joints, or use a transient "
                                      "response")])
        if q is None:
            from .static import solve_static
            q_star = jnp.asarray(solve_static(model, t).q)
        else:
            q_star = jnp.asarray(q, dtype=float)
        aux = q_star
        key = (t, q is None)

        def objective(x, q_star):
            m = Model(top=model.top, p=fn(x), names=model.names)
            q_lin = _equilibrium_correction(m, q_star, t) if q is None else q_star
            return response(_frequencies(m, q_lin, t)), jnp.asarray(OK)
    else:
        raise ModelError([Problem("sensitivity", f"analysis must be 'transient' or 'modes', "
                                  f"got {analysis!r}", "choose one of those")])

    # one traced program per (structure and other values of the model, parameters, response,
    # settings): repeated calls (an optimizer's loop) only run it
    from ..parameters import with_parameters

    placeholder = with_parameters(mechanism, {p_: 0.0 for p_ in params}, check=False)
    key = (analysis, mode, formulation, tuple(params), response, key,
           repr(placeholder.gravity), tuple(repr(it) for it in placeholder.items))
    run = _COMPILED.get(key)
    if run is None:
        if mode == "reverse":
            run = jax.jit(jax.value_and_grad(objective, has_aux=True))
        else:
            def fwd(x, a):
                val, code = objective(x, a)
                return val, (val, code)

            jac = jax.jit(jax.jacfwd(fwd, has_aux=True))
            run = lambda x, a: (lambda g, vc: (vc, g))(*jac(x, a))   # noqa: E731
        while len(_COMPILED) >= 16:
            _COMPILED.pop(next(iter(_COMPILED)))
        _COMPILED[key] = run
    (val, code), grad = run(x0, aux)
    if int(code) != OK:
        raise SimulationError("a time step did not converge in the sensitivity run",
                              remedy="reduce dt, or check the run with flexlink.simulate")
    val, grad = float(val), np.asarray(grad, dtype=float)
    if not (np.isfinite(val) and np.all(np.isfinite(grad))):
        raise SimulationError("the response or its gradient is not finite (NaN or inf)",
                              remedy="check that the response is defined (e.g. fibre stresses "
                                     "need A, I and fibre_distance of the link)")
    return SensitivityResult(val, dict(zip(params, grad.tolist())),
                             dict(zip(params, np.asarray(x0).tolist())), mode)


def _equilibrium_correction(model: Model, q_star, t):
    """The static equilibrium q* (concrete, from `solve_static`) made differentiable in the
    parameters by one Newton correction with the stiffness matrix at q* held constant."""
    from ..kane.residual import residual, tangent

    free = np.asarray(model.top.free, dtype=np.int32)
    zero = jnp.zeros_like(q_star)
    t = jnp.asarray(t, dtype=float)
    q, qd, _ = with_prescribed(model, t, q_star, zero, zero)
    k = jax.lax.stop_gradient(tangent(model, q, qd, zero, t, 1.0, 0.0, 0.0)[free])
    return q.at[free].add(-jnp.linalg.solve(k, residual(model, q, qd, zero, t)[free]))


def _frequencies(model: Model, q, t):
    """Undamped natural frequencies ω [rad/s] (ascending) of K x = ω² M x about q at time t
    (the drives' speeds at t included), as a differentiable jax function (Cholesky of M,
    symmetric eigenvalues)."""
    from ..kane.residual import tangent

    free = np.asarray(model.top.free, dtype=np.int32)
    zero = jnp.zeros_like(q)
    t = jnp.asarray(t, dtype=float)
    q, qd, _ = with_prescribed(model, t, q, zero, zero)
    m = tangent(model, q, qd, zero, t, 0.0, 0.0, 1.0)[free]
    k = tangent(model, q, qd, zero, t, 1.0, 0.0, 0.0)[free]
    m, k = 0.5 * (m + m.T), 0.5 * (k + k.T)
    chol = jnp.linalg.cholesky(m)
    a = jsl.solve_triangular(chol, jsl.solve_triangular(chol, k, lower=True).T, lower=True)
    w2 = jnp.linalg.eigvalsh(0.5 * (a + a.T))
    return jnp.sqrt(jnp.maximum(w2, 0.0))
