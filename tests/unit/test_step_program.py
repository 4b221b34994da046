"""The compiled step equations are fused arithmetic: no `dot` library call is left in the
residual or the iteration matrix of planar, spatial, looped and force-element models (every
small product is written as a sum of products, `flexlink.frames.mm`/`mv`), and the residual
of the step equations equals the Kane residual of the state it builds."""
import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from flexlink.integrators.generalized_alpha import GeneralizedAlpha
from flexlink.integrators.state import State
from flexlink.io.model_file import load_model
from flexlink.kane.equations import constrained_residual
from flexlink.library import slider_crank
from flexlink.library.spatial_loops import rssr
from flexlink.model.derived import with_derived
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _models():
    # as the programs see them: with the derived constants filled at their entry (their
    # computation, once per call outside the loops, may use library products)
    yield "slider_crank", with_derived(slider_crank(elements=2).compile())
    yield "rssr", with_derived(rssr().compile())
    yield "andrews_squeezer", with_derived(
        load_model(EXAMPLES / "andrews_squeezer.toml")[0].compile())


def _state(model, seed=3):
    # every term of the residual non-zero: the structure, not a solution, is checked
    g = np.random.default_rng(seed)
    n, nf, nc = model.top.n_full, np.asarray(model.top.free).size, model.top.n_constraints
    return State(jnp.asarray(1e-4), model.p.q0 + 1e-4 * g.normal(size=n),
                 model.p.qd0 + g.normal(size=n), jnp.asarray(10.0 * g.normal(size=n)),
                 jnp.asarray(10.0 * g.normal(size=nf)), jnp.asarray(g.normal(size=nc)))


@pytest.mark.parametrize("name,model", list(_models()), ids=lambda v: v if isinstance(v, str)
                         else "")
def test_step_equations_have_no_library_products(name, model):
    eq = GeneralizedAlpha().step_equations(model, _state(model), 1e-5)
    for f in (eq.residual, lambda x: eq.factor(x, None)):
        hlo = jax.jit(f).lower(eq.x0).compile().as_text()
        assert not re.search(r" dot\(", hlo), name


def test_step_residual_is_the_constrained_kane_residual():
    model = slider_crank(elements=2).compile()
    eq = GeneralizedAlpha().step_equations(model, _state(model), 1e-5)
    x = eq.x0 + 0.01
    q, qd, qdd = eq.full(x)
    nf = len(model.top.free)
    # the dynamic rows do not depend on the constraint scaling c_K
    ref = jax.jit(lambda: constrained_residual(model, q, qd, qdd, x[nf:], eq.t1, 1.0))()
    got = jax.jit(eq.residual)(x)
    np.testing.assert_allclose(got[:nf], ref[:nf], rtol=1e-12,
                               atol=1e-12 * float(jnp.max(jnp.abs(ref[:nf]))))
