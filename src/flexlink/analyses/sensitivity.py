"""Exact derivatives of results with respect to named parameters, forward and reverse mode.

    sens = flexlink.sensitivity(
        mech, ["rod.diameter", "rod.E"],
        lambda s: s.peak(s.fibre_stress("rod")),        # a scalar of the traced solution
        t_end=0.05, dt=1e-5, mode="reverse")
    sens.value, sens.gradient["rod.diameter"]

How: the transient run is the stepping core's (`flexlink.integrators.loop.trajectory`): the same
step, Newton, matrix reuse and sub-step retries as `simulate`, so the values are those of
`simulate` and the derivatives those of that discrete solution. Derivatives come from the
`ImplicitAdjoint` strategy: each converged (sub-)step x* of F(x; x_n, p) = 0 is differentiated
as the implicit function, dx = −S⁻¹ (∂F/∂p dp + ∂F/∂x_n dx_n) with S = ∂F/∂x at x* (the
discrete adjoint, exact to the Newton tolerance). S⁻¹ is applied matrix-free by GMRES
preconditioned with the step's Newton matrix (derivative_solver='iterative') or by factoring
the exact S at every step ('direct'). Reverse mode recomputes each step's linearization in the
backward pass (`jax.checkpoint`), keeping only x*, the retry level and the Newton matrix per
step. The start (loop assembly, the equilibrium start `initial` = "static" | "steady", the static
equilibrium of modes) is made differentiable by one Newton correction with its matrix held
constant (`flexlink.analyses.start_derivative`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl
import numpy as np

from ..errors import ModelError, Problem, SimulationError
from ..integrators.adjoint import ImplicitAdjoint
from ..integrators.codes import OK
from ..integrators.generalized_alpha import GeneralizedAlpha
from ..integrators.loop import step_count, trajectory
from ..integrators.state import initial_state
from ..kane.equations import with_prescribed
from ..kane.residual import residual, tangent
from ..model.derived import with_derived
from ..model.model import Model
from ..parameters import ParameterFunction, get_parameter, parameter_function
from ..results.traced import TracedSolution
from ..runtime import release_programs_if_needed
from ..spec import Mechanism
from .assembly import assemble
from .initial_state import check_initial, equilibrium_start
from .simulate import check_settings
from .start_derivative import (assembly_correction, check_differentiable_start,
                               start_correction, start_unknowns)
from .static import solve_static

DERIVATIVE_SOLVERS = ("iterative", "direct")
_ADJOINT = {"iterative": "krylov", "direct": "direct"}


def differentiable_trajectory(model: Model, dt: float, n_steps: int, *,
                              integrator: GeneralizedAlpha | None = None, t0: float = 0.0,
                              q0=None, qd0=None, save_every: int = 1,
                              derivative_solver: str = "iterative") -> TracedSolution:
    """A transient run as a pure jax function, differentiable in forward and reverse mode
    through every parameter inside `model.p` (module doc): the stepping core's `trajectory`
    with the `ImplicitAdjoint` strategy. q0, qd0: full initial state (for closed loops an
    assembled one, see `sensitivity`); save_every: keep every k-th step;
    derivative_solver: 'iterative' (GMRES preconditioned by the Newton matrix) or 'direct'
    (the exact matrix factored at every step)."""
    if derivative_solver not in DERIVATIVE_SOLVERS:
        raise ModelError([Problem("sensitivity", f"derivative_solver must be one of "
                                  f"{DERIVATIVE_SOLVERS}, got {derivative_solver!r}",
                                  "choose 'iterative' or 'direct'")])
    integ = integrator or GeneralizedAlpha()
    model = with_derived(model)
    q0 = model.p.q0 if q0 is None else q0
    qd0 = model.p.qd0 if qd0 is None else qd0
    st0 = initial_state(model, jnp.asarray(t0, dtype=float), q0, qd0, integ.layout(model))
    lock_check = model.top.n_constraints > 0
    carry, (t, q, qd, qdd, lam) = trajectory(
        model, integ, st0, dt, n_steps, save_every=save_every, lock_check=lock_check,
        adjoint=ImplicitAdjoint(_ADJOINT[derivative_solver]))
    return TracedSolution(model, t, q, qd, qdd, lam, carry.code)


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


@dataclass(frozen=True)
class _Objective:
    """The scalar response of a parameter vector x, and its result code: objective(x, aux).
    Frozen and hashable (the static argument of `_evaluate`): one traced program per structure,
    parameters, response and settings, reused by repeated calls."""

    analysis: str
    fn: ParameterFunction
    top: object
    names: object
    response: Callable
    settings: tuple

    def __call__(self, x, aux):
        m = Model(top=self.top, p=self.fn(x), names=self.names)
        if self.analysis == "transient":
            t0, dt, n_steps, save_every, integ, derivative_solver, initial, unknowns = \
                self.settings
            # the concrete (assembled) start, carrying the derivatives of the model's initial
            # coordinates and speeds (a parameter such as 'shoulder.angle' moves the start)
            sg = jax.lax.stop_gradient
            q_s = aux[0] + (m.p.q0 - sg(m.p.q0))
            qd_s = aux[1] + (m.p.qd0 - sg(m.p.qd0))
            q0, qd0 = assembly_correction(m, t0, q_s, qd_s)
            if initial != "undeformed":     # the equilibrium start, held coordinates from q0
                q0, qd0 = start_correction(m, initial, t0, aux[2] + (q0 - sg(q0)),
                                           aux[3] + (qd0 - sg(qd0)), unknowns=unknowns)
                q0, qd0 = assembly_correction(m, t0, q0, qd0)   # Γ q̇ = 0 at the start
            sol = differentiable_trajectory(m, dt, n_steps, integrator=integ, t0=t0, q0=q0,
                                            qd0=qd0, save_every=save_every,
                                            derivative_solver=derivative_solver)
            return self.response(sol), sol.code
        t, at_equilibrium = self.settings
        q_lin = _equilibrium_correction(m, aux, t) if at_equilibrium else aux
        return self.response(_frequencies(m, q_lin, t)), jnp.asarray(OK)


@eqx.filter_jit
def _evaluate(objective: _Objective, mode: str, x, aux):
    """((value, code), gradient) of the objective at x, in reverse or forward mode."""
    if mode == "reverse":
        return jax.value_and_grad(objective, has_aux=True)(x, aux)

    def fwd(x, a):
        val, code = objective(x, a)
        return val, (val, code)

    grad, value_code = jax.jacfwd(fwd, has_aux=True)(x, aux)
    return value_code, grad


def sensitivity(mechanism: Mechanism, parameters: Sequence[str],
                response: Callable, *, analysis: str = "transient", t_end: float | None = None,
                dt: float | None = None, mode: str = "reverse", formulation: str = "coupled",
                integrator: GeneralizedAlpha | None = None, t0: float = 0.0,
                save_every: int = 1, q=None, t: float = 0.0,
                derivative_solver: str | None = None,
                initial: str = "undeformed") -> SensitivityResult:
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
    initial: where the transient run starts, as `simulate(..., initial=)`: "undeformed",
        "static", "steady" or "quasi_static" (`flexlink.analyses.initial_state`); the start is
        differentiated too (`flexlink.analyses.start_derivative.start_correction`).
    Returns a `SensitivityResult`. Raises `SimulationError` if a step did not converge, and
    `ModelError` for unknown or non-differentiable parameters.
    """
    release_programs_if_needed()
    params = list(parameters)
    fn, model = parameter_function(mechanism, params, formulation)
    x0 = jnp.asarray([get_parameter(mechanism, p) for p in params], dtype=float)
    if mode not in ("forward", "reverse"):
        raise ModelError([Problem("sensitivity", f"mode must be 'forward' or 'reverse', got "
                                  f"{mode!r}", "choose one of those")])
    if analysis == "transient":
        if t_end is None or dt is None:
            raise ModelError([Problem("sensitivity", "a transient response needs t_end and dt",
                                      "give t_end=… and dt=… in s")])
        check_settings(t0, t_end, dt, save_every)
        if derivative_solver is None:
            derivative_solver = "iterative" if mode == "reverse" else "direct"
        if derivative_solver not in DERIVATIVE_SOLVERS:
            raise ModelError([Problem("sensitivity", f"derivative_solver must be one of "
                                      f"{DERIVATIVE_SOLVERS}, got {derivative_solver!r}",
                                      "choose 'iterative' or 'direct'")])
        q_star, qd_star = model.p.q0, model.p.qd0
        if model.top.n_constraints:
            q_star, qd_star = (jnp.asarray(v) for v in assemble(model, t0, q_star, qd_star))
        check_initial(model, initial)
        check_differentiable_start(initial)
        q_eq, qd_eq = (q_star, qd_star) if initial == "undeformed" else (
            equilibrium_start(model, t0, q_star, qd_star, initial))
        aux = tuple(jnp.asarray(v) for v in (q_star, qd_star, q_eq, qd_eq))
        settings = (t0, dt, step_count(t0, t_end, dt, save_every), save_every, integrator,
                    derivative_solver, initial, start_unknowns(model, initial, q_star))
    elif analysis == "modes":
        if model.top.n_constraints:
            raise ModelError([Problem("sensitivity", "frequency sensitivities are built for "
                                      "open chains only", "cut no joints, or use a transient "
                                      "response")])
        aux = jnp.asarray(solve_static(model, t).q if q is None else q, dtype=float)
        settings = (t, q is None)
    else:
        raise ModelError([Problem("sensitivity", f"analysis must be 'transient' or 'modes', "
                                  f"got {analysis!r}", "choose one of those")])
    objective = _Objective(analysis, fn, model.top, model.names, response, settings)
    (val, code), grad = _evaluate(objective, mode, x0, aux)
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
