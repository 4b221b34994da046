"""The constants the step reads (chain group constants, element-family constants) follow the
parameters: a model whose parameters are replaced after compiling (`eqx.tree_at` on
`model.p`) runs as the model compiled with those values (`flexlink.model.derived`)."""
import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.kane.residual import residual
from flexlink.library import slider_crank
from flexlink.model.derived import with_derived
from flexlink.parameters import with_parameters

FIELDS = lambda m: (m.p.elements, m.p.node_pos, m.p.parent_frame, m.p.child_frame,  # noqa: E731
                    m.p.joint_param, m.p.q0, m.p.qd0)


def _pair():
    mech = slider_crank(elements=3)
    a = mech.compile()
    b = with_parameters(mech, {"rod.length": 0.33, "rod.E": 1.3e11}).compile()
    c = eqx.tree_at(FIELDS, a, FIELDS(b))    # a's structure with b's values
    return b, c


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_replaced_parameters_reach_the_residual_and_the_run():
    b, c = _pair()
    n = b.top.n_full
    rng = np.random.default_rng(3)
    q = jnp.asarray(b.p.q0 + 1e-3 * rng.standard_normal(n))
    qd, qdd = (jnp.asarray(rng.standard_normal(n)) for _ in range(2))
    rb = np.asarray(residual(b, q, qd, qdd, 0.01))
    for model in (c, with_derived(c)):
        np.testing.assert_allclose(np.asarray(residual(model, q, qd, qdd, 0.01)), rb,
                                   rtol=1e-12, atol=1e-9 * np.max(np.abs(rb)))
    sb, sc = (fl.simulate(m, 2e-4, 1e-5) for m in (b, c))
    np.testing.assert_allclose(sc.q, sb.q, rtol=0, atol=1e-13)


def test_pack_leaves_the_derived_constants_to_the_programs():
    b, _ = _pair()
    assert b.p.chain is None and b.p.element_constants == ()
    d = with_derived(b)
    assert d.p.chain is not None and len(d.p.element_constants) == len(b.top.families)
