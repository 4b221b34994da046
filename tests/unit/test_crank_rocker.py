"""`flexlink.library.crank_rocker`: the crank-rocker of the design-study benchmarks (ground
0.30 m, rigid crank 0.08 m at 120 rad/s, steel coupler 0.28 m and rocker 0.20 m of 8 mm with
8 and 6 elements), read back from its compiled model as a Grashof four-bar."""
import pytest

from flexlink.analyses.loop_geometry import four_bar, grashof, loops
from flexlink.library import crank_rocker
from flexlink.spec import ElasticLink


def test_crank_rocker_is_the_benchmark_four_bar():
    mech = crank_rocker()
    links = {it.name: it for it in mech.items if isinstance(it, ElasticLink)}
    assert {k: (v.length, v.elements, v.diameter) for k, v in links.items()} == {
        "coupler": (0.28, 8, 0.008), "rocker": (0.20, 6, 0.008)}
    assert all(v.E == 2.0e11 and v.density == 7850.0 for v in links.values())
    crank = next(it for it in mech.items if it.name == "crank_joint")
    assert crank.drive.speed == 120.0
    model = mech.compile()
    (loop,) = loops(model)
    fb = four_bar(model, loop)
    assert fb is not None
    assert fb.lengths == pytest.approx({"ground": 0.30, "crank": 0.08, "coupler": 0.28,
                                        "rocker": 0.20}, abs=1e-12)
    assert "the crank turns fully" in grashof(fb.lengths)
    other = crank_rocker(coupler_elements=3, rocker_elements=2, crank_speed=50.0)
    assert [it.elements for it in other.items if isinstance(it, ElasticLink)] == [3, 2]
