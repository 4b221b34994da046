"""Spin-up beam from its model file, in Python (the same as `flexlink run spin_up_beam.toml`).

Reproduces the reference tip displacement v_tip(1 s) = -2.0543e-2 m (see spin_up_beam.toml);
run with a longer t_end for the whole manoeuvre (min v_tip = -0.5753 m at 6.77 s).
"""
from pathlib import Path

import flexlink as fl
from flexlink.io.model_file import load_model
from flexlink.io.netcdf import write_results
from flexlink.results.dataset import to_dataset

here = Path(__file__).parent
mech, analyses = load_model(here / "spin_up_beam.toml")
a = analyses["transient"]
sol = fl.simulate(mech.compile(formulation=a.formulation), 1.0, a.dt,
                  integrator=fl.GeneralizedAlpha(rho_inf=a.rho_inf), save_every=a.save_every)
ds = to_dataset(sol, mech, model_file=here / "spin_up_beam.toml")
print(f"v_tip(1 s) = {float(ds['beam_tip_transverse'][-1]):.5e} m (reference -2.0543e-02 m)")
write_results(ds, "spin_up_beam.nc")
