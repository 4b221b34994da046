"""Campbell diagrams (issue 25): the rotating cantilever's chordwise (planar) and flapwise
(spatial) curves, MAC-tracked and labelled, equal the benchmark table
rotating_cantilever_frequencies.toml at every gamma to its tolerance_relative (16 elements, as
the file says); MAC tracking follows a flap curve through its crossing with a chord curve
(against the same table, rescaled); the speed is a parameter (equal to a model compiled at
that speed); the engine-order crossings equal a root found on `modes` directly. (Bad
settings, one error each: tests/product/test_campbell_cli.py.)"""
import numpy as np
import pytest
import scipy.optimize

import flexlink as fl
from flexlink.benchmarks import load_case
from flexlink.joints.spatial import SpatialRevoluteJoint
from flexlink.library import spinning_beam

CASE = load_case("rotating_cantilever_frequencies")
P = CASE["parameters"]
REF = np.asarray(CASE["reference"]["rows"], dtype=float)
COLS = CASE["reference"]["columns"]
TOL = CASE["reference"]["tolerance_relative"]
T = np.sqrt(P["mass_per_length"] * P["length"] ** 4 / P["bending_stiffness_EI"])
GAMMA = REF[:, 0]


def column(name):
    return REF[:, COLS.index(name)]


def beam(dim=2, elements=16):
    return spinning_beam(length=P["length"], EA=P["axial_stiffness_EA"],
                         EI=P["bending_stiffness_EI"], mass_per_length=P["mass_per_length"],
                         speed=1.0, elements=elements, dim=dim)


@pytest.fixture(scope="module")
def planar():
    return fl.campbell(beam(2), GAMMA / T, n_modes=4)


def test_planar_chordwise_curves_equal_the_benchmark_table(planar):
    assert planar.labels == ["chordwise 1", "chordwise 2", "chordwise 3", "chordwise 4"]
    for k in (1, 2):
        got = planar.curve(f"chordwise {k}") * T
        rel = np.abs(got - column(f"chord{k}")) / column(f"chord{k}")
        assert rel.max() < TOL, (k, rel)
    assert planar.mac[1:].min() > 0.99 and not planar.warnings


def test_speed_is_a_parameter_equal_to_a_model_compiled_at_that_speed():
    """The diagram sets the drive speed in the compiled parameters; a Rayleigh-damped beam
    compiled at each speed gives the same frequencies and damping ratios."""
    mech = beam(2, elements=8).replace("beam", rayleigh_beta=2e-3)
    speeds = np.array([0.0, 3.0, 7.0])
    res = fl.campbell(mech, speeds, n_modes=3)
    assert np.all(res.damping_ratio[:, 0] > 1e-4)
    for i, s in enumerate(speeds):
        m = fl.modes(mech.replace("hub", drive=fl.ConstantSpeed(speed=float(s))).compile(),
                     gyroscopic=True, n_modes=3)
        np.testing.assert_allclose(res.frequencies[i], m.frequencies, rtol=1e-10)
        np.testing.assert_allclose(res.damping_ratio[i], m.damping_ratio, rtol=1e-8,
                                   atol=1e-12)


def test_engine_order_crossings_equal_roots_found_on_modes(planar):
    """Order 1 and 2 with the first chordwise curve: the crossing speed from the spline
    through the grid equals brentq on ω(Ω) − kΩ evaluated by `modes` (to 1e-4)."""
    model = beam(2).compile()

    def g(speed, k):
        m = fl.modes(fl.analyses.campbell.with_drive_speed(model, 0, speed), n_modes=1)
        return m.frequencies[0] - k * speed

    for k in (1.0, 2.0):
        got = [c for c in planar.crossings if c.label == "chordwise 1" and c.order == k]
        assert len(got) == 1
        ref = scipy.optimize.brentq(g, 0.5 * got[0].speed, 1.5 * got[0].speed, args=(k,),
                                    xtol=1e-10)
        assert got[0].speed == pytest.approx(ref, rel=1e-4)
        assert got[0].frequency == pytest.approx(k * ref, rel=1e-4)
    assert np.all(np.diff(planar.critical_speeds) >= 0)


@pytest.fixture(scope="module")
def spatial():
    return fl.campbell(beam(3), GAMMA / T, n_modes=6)


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass
def test_spatial_flapwise_and_chordwise_curves_equal_the_benchmark_table(spatial):
    """The same beam in space: three flapwise curves (out of the plane of rotation) and two
    chordwise ones, labelled from their shapes, equal the table's columns. At gamma = 0 each
    flap/chord pair is degenerate: the labels there come from the aligned basis."""
    assert sorted(spatial.labels) == sorted(["chordwise 1", "chordwise 2", "chordwise 3",
                                             "flapwise 1", "flapwise 2", "flapwise 3"])
    for name, label in (("flap1", "flapwise 1"), ("flap2", "flapwise 2"),
                        ("flap3", "flapwise 3"), ("chord1", "chordwise 1"),
                        ("chord2", "chordwise 2")):
        got = spatial.curve(label) * T
        rel = np.abs(got - column(name)) / column(name)
        assert rel.max() < TOL, (label, rel)
    share = spatial.energy_shares
    for c, kind in enumerate(spatial.kinds):
        assert share[c, fl.analyses.campbell.KINDS.index(kind)] > 0.99
    assert spatial.mac[1:].min() > 0.99


def _rect_beam():
    """The spatial beam with a flap stiffness EIy = EI and a chord stiffness EIz = 4 EI: at
    rest chord 1 = 2 flap 1, and flap 1 stiffens faster, so the two cross near Ω T = 6.1."""
    m = fl.Mechanism("rectangular_spinning_beam", gravity=(0.0, 0.0, 0.0), dim=3)
    EI, EA, rhoA = P["bending_stiffness_EI"], P["axial_stiffness_EA"], P["mass_per_length"]
    m.add(fl.ElasticLink(name="beam", length=P["length"], elements=16, EA=EA, EIy=EI,
                         EIz=4 * EI, mass_per_length=rhoA, GJ=EI / 1.3,
                         polar_mass_moment=2 * rhoA * EI / EA))
    m.add(SpatialRevoluteJoint(name="hub", parent="ground", child="beam", axis=(0.0, 0.0, 1.0),
                               drive=fl.ConstantSpeed(speed=1.0)))
    return m


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass
def test_mac_tracking_follows_the_flap_curve_through_its_crossing_with_chord(spatial):
    """Reference: flap 1 is the table's flap1 (flap bending does not see EIz); chord 1 is the
    table's chord1 of the stiffer beam, T' = T/2: ω(Ω) = 2 chord1(Ω T / 2) / T. Speeds
    Ω T = 0, 2, ..., 12 (Ω T / 2 on the table's rows)."""
    gam = np.arange(0.0, 13.0, 2.0)
    res = fl.campbell(_rect_beam(), gam / T, n_modes=4)
    flap, chord = res.curve("flapwise 1") * T, res.curve("chordwise 1") * T
    flap_ref = np.interp(gam, GAMMA, column("flap1"))
    chord_ref = 2.0 * np.interp(gam / 2.0, GAMMA, column("chord1"))
    assert np.all(np.isin(gam, GAMMA)) and np.all(np.isin(gam / 2, GAMMA))
    assert np.max(np.abs(flap - flap_ref) / flap_ref) < TOL
    assert np.max(np.abs(chord - chord_ref) / chord_ref) < TOL
    # they do cross: flap below chord at rest, above at the end; sorted by frequency the
    # lowest mode changes identity, the tracked curves do not
    assert flap[0] < chord[0] and flap[-1] > chord[-1]
    fc = res.labels.index("flapwise 1")
    assert res.mode_index[0, fc] == 0 and res.mode_index[-1, fc] == 1
    assert res.mac[1:, :2].min() > 0.99
