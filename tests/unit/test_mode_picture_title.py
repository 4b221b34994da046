"""Mode pictures and animations are titled by the mode: number, frequency [Hz] and damping
ratio, not by a time (issue 23)."""
import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

import flexlink as fl  # noqa: E402
from flexlink.io.modes_command import mode_pictures_dataset, mode_title  # noqa: E402
from flexlink.viz.plots import draw  # noqa: E402



def cantilever(beta: float):
    """A clamped beam of 4 elements with Rayleigh damping beta [s]."""
    m = fl.Mechanism("cantilever")
    m.add(fl.ElasticLink(name="beam", length=1.2, elements=4, EA=1e6, EI=50.0,
                         mass_per_length=2.0, rayleigh_beta=beta),
          fl.ClampJoint(name="wall", parent="ground", child="beam"))
    return m


def test_a_mode_drawing_is_titled_with_number_frequency_and_damping():
    mech = cantilever(1e-4)          # Rayleigh beta: a damped mode
    model = mech.compile()
    res = fl.modes(model, n_modes=3)
    f2 = float(res.frequencies[1]) / (2 * math.pi)
    z2 = float(res.damping_ratio[1])
    assert z2 > 0
    title = mode_title(res, 2)
    assert title == (f"mode 2: f = {f2:.5g} Hz (ω = {float(res.frequencies[1]):.5g} rad/s), "
                     f"ζ = {z2:.3g}")
    ds, sol = mode_pictures_dataset(res, model, mech, 2)
    fig, ax = plt.subplots()
    try:
        for i in (0, ds.sizes["time"] // 4):          # the picture's frame and any other one
            draw(ax, ds, i)
            shown = ax.get_title()
            assert title in shown and "t = " not in shown, shown
    finally:
        plt.close(fig)
