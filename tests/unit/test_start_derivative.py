"""The differentiated start of a run (`flexlink.analyses.start_derivative`): a run started in
static equilibrium carries the derivative of the start sag (a gravity-loaded cantilever whose
sag depends on EI and ρA), equal to central differences of `simulate(..., initial="static")`;
the correction keeps the concrete start's value; a start without a derivative is refused."""
import jax.numpy as jnp
import numpy as np
import pytest

import flexlink as fl
from flexlink.analyses.initial_state import equilibrium_start
from flexlink.analyses.start_derivative import start_correction, start_unknowns
from flexlink.library import cantilever
from flexlink.parameters import with_parameters

TIGHT = fl.GeneralizedAlpha(atol=1e-14, rtol=1e-13)


def test_correction_keeps_the_static_start():
    model = cantilever(elements=3, gravity=9.81, EI=50.0).compile()
    q0, qd0 = np.asarray(model.p.q0), np.asarray(model.p.qd0)
    q, qd = equilibrium_start(model, 0.0, q0, qd0, "static")
    assert np.abs(q).max() > 1e-3                          # it sags
    unknowns = start_unknowns(model, "static", q0)
    assert len(unknowns) == 9                              # 3 nodes × (u, w, θ)
    qc, qdc = start_correction(model, "static", 0.0, jnp.asarray(q), jnp.asarray(qd),
                               unknowns=unknowns)
    np.testing.assert_allclose(np.asarray(qc), q, rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.asarray(qdc), 0.0, atol=0)
    with pytest.raises(fl.ModelError, match="no derivative"):
        start_correction(model, "running", 0.0, jnp.asarray(q), jnp.asarray(qd))


@pytest.mark.slow
def test_static_start_sag_against_central_differences():
    m = cantilever(elements=3, gravity=9.81, EI=50.0)
    t_end, dt = 0.02, 2e-3

    def tip(mech):
        sol = fl.simulate(mech.compile(), t_end, dt, integrator=TIGHT, initial="static")
        return sol.node_displacement("beam", "tip")[-1, 1]

    sens = fl.sensitivity(m, ["beam.EI", "beam.mass_per_length"],
                          lambda s: s.node_displacement("beam", "tip")[-1, 1], t_end=t_end,
                          dt=dt, integrator=TIGHT, initial="static")
    # started at rest in equilibrium, the tip stays at the static sag −ρA g L⁴ / (8 EI)
    assert sens.value == pytest.approx(-9.81 / (8 * 50.0), rel=1e-6)
    assert sens.value == pytest.approx(tip(m), rel=1e-9)
    for path, g in sens.gradient.items():
        x = sens.parameters[path]
        h = 1e-4 * x
        fd = (tip(with_parameters(m, {path: x + h})) - tip(with_parameters(m, {path: x - h}))
              ) / (2 * h)
        assert g == pytest.approx(fd, rel=1e-5), path
        assert abs(g) > 1e-6
