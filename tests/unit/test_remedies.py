"""Every remedy a failure suggests names a model-file key that exists and changes the run."""
import pytest

import flexlink as fl
from flexlink.analyses.simulate import failure_error
from flexlink.integrators.codes import NON_FINITE, NOT_CONVERGED, Code
from flexlink.io.model_file import load_model
from flexlink.io.schema import INTEGRATOR_KEYS, TransientS
from flexlink.spec import JOINT_TYPES

PENDULUM = """schema_version = 1
gravity = [0.0, -9.81]
[[rigid_body]]
name = "bob"
mass = 1.0
inertia = 0.01
com = [0.5, 0.0]
[[joint]]
name = "pin"
type = "revolute"
parent = "ground"
child = "bob"
angle = 0.3
[[analysis]]
type = "transient"
formulation = "rigid"
t_end = 0.05
dt = 0.01
rtol = 1e-12
atol = 1e-14
modified = false
max_halvings = 0
"""


def _all_remedies(model):
    out = [r for c in Code for r in c.remedies]
    for code in (NOT_CONVERGED, NON_FINITE):
        out += failure_error(model, code, model.p.q0, time=0.0, residual=1.0, iterations=3,
                             dt=1e-3, integ=fl.GeneralizedAlpha(),
                             allow_redundant=False).remedies
    return out


def _key_exists(key):
    table, field = key.split(".")
    if table == "analysis":
        return field in TransientS.model_fields
    if table == "joint":
        return any(field in cls.model_fields for cls in JOINT_TYPES.values())
    return False


def test_every_remedy_key_is_a_model_file_key(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(PENDULUM)
    mech, _ = load_model(f)
    keys = {r.key for r in _all_remedies(mech.compile(formulation="rigid")) if r.key}
    assert {"analysis.dt", "analysis.max_iter", "analysis.max_halvings", "analysis.rho_inf",
            "analysis.allow_redundant"} <= keys
    for key in keys:
        assert _key_exists(key), key


def test_solver_settings_of_the_analysis_table_reach_the_integrator(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(PENDULUM.replace("max_halvings = 0", "max_halvings = 0\nmax_iter = 7\n"
                                  "contraction = 0.2\nrho_inf = 0.6\nsolver = \"dense\"\n"
                                  "atol_velocity = 1e-9\nrtol_force = 1e-4"))
    a = load_model(f)[1]["transient"]
    integ = a.integrator()
    assert (integ.max_iter, integ.contraction, integ.rho_inf, integ.solver, integ.rtol,
            integ.atol_velocity, integ.rtol_force, integ.modified, integ.max_halvings) == \
        (7, 0.2, 0.6, "dense", 1e-12, 1e-9, 1e-4, False, 0)
    # every integrator key of the table is a GeneralizedAlpha setting with the same default
    plain = TransientS(type="transient", t_end=1.0, dt=0.1).integrator()
    for k in INTEGRATOR_KEYS:
        assert getattr(plain, k) == getattr(fl.GeneralizedAlpha(), k)


def test_following_the_remedy_in_the_model_file_makes_the_run_pass(tmp_path):
    """One full-Newton iteration at a tight tolerance cannot converge: the error names
    analysis.max_iter (and max_halvings, dt); setting max_iter in the file fixes the run."""
    f = tmp_path / "p.toml"
    f.write_text(PENDULUM + "max_iter = 1\n")
    mech, an = load_model(f)
    model = mech.compile(formulation="rigid")
    a = an["transient"]
    with pytest.raises(fl.SimulationError) as err:
        fl.simulate(model, a.t_end, a.dt, integrator=a.integrator(), monitors=None)
    keys = [r.key for r in err.value.remedies]
    assert "analysis.max_iter" in keys and "analysis.max_halvings" in keys
    assert "max_iter (now 1)" in str(err.value)
    for text in (PENDULUM + "max_iter = 4\n",):
        f.write_text(text)
        mech, an = load_model(f)
        a = an["transient"]
        sol = fl.simulate(mech.compile(formulation="rigid"), a.t_end, a.dt,
                          integrator=a.integrator(), monitors=None)
        assert sol.t[-1] == pytest.approx(a.t_end)
