"""A run that fails because its loop cannot close says so first (issue 23): `geometry_gap`
finds the open loop over the run up to the failure, and the failure's message and remedies
name the geometry before any step-size remedy."""
import pytest

import flexlink as fl
from flexlink.analyses.loop_gap import geometry_gap
from flexlink.library.four_bar import four_bar


def test_geometry_gap_finds_the_lock_of_a_non_grashof_four_bar():
    # crank 0.4: the pin gets 0.7 m from the rocker pivot at 180 deg (t = 0.142 s), 0.05 m
    # beyond coupler + rocker; after 270 deg (t = 0.22 s) it closes again
    model = four_bar(crank=0.4, elastic_coupler=True, elements={"coupler": 2}).compile()
    joint, gap, strain, t = geometry_gap(model, 0.2, model.p.q0)
    assert joint == "loop" and gap == pytest.approx(0.05, rel=2e-2)
    assert strain == pytest.approx(gap / 0.35) and 0.11 < t < 0.18
    ok = four_bar(elastic_coupler=True, elements={"coupler": 2}).compile()
    assert geometry_gap(ok, 0.3, ok.p.q0) is None


@pytest.mark.slow
def test_a_locking_run_names_the_geometry_first():
    m = four_bar(crank=0.4, elastic_coupler=True, elements={"coupler": 2})
    sol = fl.simulate(m.compile(), 0.2, 1e-3, raise_on_failure=False, monitors=None)
    err = sol.failure
    assert err is not None
    text = str(err)
    assert text.startswith("the loop closed by 'loop' cannot close as a rigid mechanism"), text
    assert "strain of about 0.14" in text
    assert err.remedies[0].text.startswith("change the lengths or joint places of the loop")
    assert all(r.key != "analysis.allow_redundant" for r in err.remedies)
