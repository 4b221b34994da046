"""`flexlink sweep` and flexlink.distributed: the CLI in-process equals `flexlink.sweep`, a real
LocalCluster of 2 worker processes gives the same results, a worker killed mid-sweep loses and
duplicates nothing, bad input is exit code 2 with a message and no traceback."""
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import flexlink as fl
from flexlink.cli import app
from flexlink.distributed import start_local_cluster, sweep_file
from flexlink.io.sweep_command import parse_param, parse_values
from flexlink.io.model_file import load_model

ROOT = Path(__file__).resolve().parents[2]
SPIN = ROOT / "examples" / "spin_up_beam.toml"
EI = np.linspace(1e4, 2e4, 4)
T_END = 0.5


@pytest.fixture(scope="module")
def reference():
    """`flexlink.sweep` run directly on the file's mechanism (t_end shortened)."""
    mech, an = load_model(SPIN)
    a = an["transient"]

    def run(values, t_end):
        return fl.sweep(mech, {"beam.EI": values}, t_end=t_end, dt=a.dt, save_every=a.save_every,
                        integrator=fl.GeneralizedAlpha(rho_inf=a.rho_inf), batch_size=2)
    return run


def _same(ds, res):
    np.testing.assert_array_equal(ds["variant"].values, np.arange(res.n_variants))
    np.testing.assert_array_equal(ds["beam.EI"].values, res.parameters["beam.EI"])
    np.testing.assert_allclose(ds["time"].values, res.t, rtol=0, atol=1e-15)
    for k in ("q", "qd"):
        ref = getattr(res, k)
        np.testing.assert_allclose(ds[k].values, ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))
    np.testing.assert_array_equal(ds["code"].values, res.code)
    tip = np.stack([res.solution(k).node_displacement("beam", "tip")[:, 1]
                    for k in range(res.n_variants)])
    np.testing.assert_allclose(ds["beam_tip_transverse"].values, tip, rtol=0,
                               atol=1e-12 * np.max(np.abs(tip)))


@pytest.mark.slow
def test_cli_in_process_equals_sweep(tmp_path, reference):
    out = tmp_path / "s.nc"
    r = CliRunner().invoke(app, ["sweep", str(SPIN), "--param", "beam.EI=1e4:2e4:4",
                                 "--t-end", str(T_END), "--batch-size", "2", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "variants: 4   completed: 4   failed: 0" in r.output
    assert "variant-steps/s" in r.output
    ds = fl.load_results(out)
    assert ds["q"].dims == ("variant", "time", "coordinate")
    assert ds.attrs["n_chunks"] == 2 and ds.attrs["t_end"] == T_END
    _same(ds, reference(EI, T_END))
    assert np.max(np.abs(ds["q"].values[0] - ds["q"].values[3])) > 1e-6   # variants differ


@pytest.mark.slow
def test_cli_values_zip_grid(tmp_path, reference):
    out = tmp_path / "z.nc"
    r = CliRunner().invoke(app, ["sweep", str(SPIN), "--values", "beam.EI=1e4,2e4",
                                 "--values", "beam.EA=2.8e7,3e7", "--grid", "zip",
                                 "--t-end", "0.05", "--batch-size", "2", "-o", str(out),
                                 "--quiet"])
    assert r.exit_code == 0, r.output
    ds = fl.load_results(out)
    np.testing.assert_array_equal(ds["beam.EI"].values, [1e4, 2e4])
    np.testing.assert_array_equal(ds["beam.EA"].values, [2.8e7, 3e7])


@pytest.mark.parametrize("args, text", [
    (["--param", "beam.EI=1e4:2e4"], "START:STOP:COUNT"),
    (["--param", "beam.EI=1e4:2e4:0"], "COUNT must be ≥ 1"),
    (["--param", "beam.EI=1e4:2e4:2.5"], "COUNT must be a whole number"),
    (["--param", "beam.EI=a:2e4:3"], "START and STOP must be numbers"),
    (["--param", "beam.youngs=1:2:3"], "beam has no 'youngs'"),
    (["--param", "nobody.EI=1:2:3"], "no item called 'nobody'"),
    (["--values", "beam.EI=1e4,abc"], "'abc' is not a number"),
    (["--param", "beam.EI=-1:1e4:2"], "variant 0 (beam.EI=-1)"),
    (["--param", "beam.EI=1:2:2", "--grid", "diagonal"], "--grid"),
    (["--param", "beam.EI=1:2:2", "--t-end", "-1"], "--t-end"),
    (["--param", "beam.EI=1:2:2", "--batch-size", "0"], "--batch-size"),
    (["--param", "beam.EI=1:2:2", "--workers", "0"], "--workers"),
    (["--param", "beam.EI=1:2:2", "--workers", "many"], "integer ≥ 1 or 'auto'"),
    ([], "no parameter to sweep"),
])
def test_bad_input_exit_2(tmp_path, args, text):
    r = CliRunner().invoke(app, ["sweep", str(SPIN), *args, "-o", str(tmp_path / "x.nc")])
    assert r.exit_code == 2, r.output
    assert text in r.output
    assert "fix:" in r.output
    assert "Traceback" not in r.output
    assert r.exception is None or isinstance(r.exception, SystemExit)
    assert not (tmp_path / "x.nc").exists()


def test_parse_items():
    assert parse_param("rod.E=1:3:3")[1].tolist() == [1.0, 2.0, 3.0]
    assert parse_param("rod.E = 5 : 7 : 1")[1].tolist() == [5.0]
    assert parse_values("tip_load.force[1]=-1,-2.5e1")[1].tolist() == [-1.0, -25.0]
    with pytest.raises(fl.ModelError, match="not a finite"):
        parse_values("rod.E=1,inf")


def test_missing_file_exit_2(tmp_path):
    r = CliRunner().invoke(app, ["sweep", str(tmp_path / "none.toml"), "--param", "a.b=1:2:2"])
    assert r.exit_code == 2 and "cannot read the model file" in r.output


@pytest.mark.slow
def test_failed_task_gets_a_code_others_written(monkeypatch, reference):
    """A chunk whose task fails permanently: its variants get code 6 (TASK_FAILED), NaN states
    and the failure text; the other chunks are still returned (threads cluster, cheap)."""
    from distributed import Client, LocalCluster

    import flexlink.distributed as fd

    real = fd.run_chunk

    def flaky(text, label, indices, *a):
        if 2 in indices:
            raise RuntimeError("simulated failure of this task")
        return real(text, label, indices, *a)

    monkeypatch.setattr(fd, "run_chunk", flaky)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as lc, Client(lc) as client:
        st = {}
        ds = sweep_file(SPIN, {"beam.EI": EI}, t_end=T_END, batch_size=2, client=client,
                        stats=st)
    assert list(ds["code"].values) == [0, 0, fd.TASK_FAILED, fd.TASK_FAILED]
    assert list(st["failed_chunks"]) == [1]
    assert "simulated failure" in str(ds["message"].values[2])
    assert np.all(np.isnan(ds["q"].values[2:])) and np.all(np.isnan(ds["beam_tip_transverse"][2:]))
    ref = reference(EI, T_END)
    np.testing.assert_allclose(ds["q"].values[:2], ref.q[:2], rtol=0,
                               atol=1e-12 * np.max(np.abs(ref.q)))
    assert "6: the task running this variant failed" in ds["code"].attrs["flag_meanings"]


def test_workers_auto_runs_a_small_sweep_in_process_and_a_large_one_on_every_core():
    """`--workers auto` (the default): in-process below AUTO_MIN_VARIANT_STEPS variant-steps,
    for one variant or on one core; else one worker per core, at most one per variant."""
    from flexlink.distributed import AUTO_MIN_VARIANT_STEPS, auto_workers, plan_sweep

    small = plan_sweep(SPIN, {"beam.EI": np.linspace(1e4, 2e4, 5)}, t_end=T_END)
    assert 5 * T_END / 1e-3 < AUTO_MIN_VARIANT_STEPS      # the file's dt is 1e-3 s
    assert auto_workers(small, cpus=8) is None
    big = plan_sweep(SPIN, {"beam.EI": np.linspace(1e4, 2e4, 5)}, t_end=50.0)
    assert 5 * 50.0 / 1e-3 >= AUTO_MIN_VARIANT_STEPS
    assert auto_workers(big, cpus=2) == 2 and auto_workers(big, cpus=8) == 5
    assert auto_workers(big, cpus=1) is None
    one = plan_sweep(SPIN, {"beam.EI": [1e4]}, t_end=400.0)
    assert auto_workers(one, cpus=8) is None


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_default_workers_is_auto_and_a_small_sweep_runs_in_process(tmp_path):
    r = CliRunner().invoke(app, ["sweep", str(SPIN), "--values", "beam.EI=1e4,2e4", "--t-end",
                                 "0.01", "-o", str(tmp_path / "x.nc"), "--quiet"])
    assert r.exit_code == 0, r.output
    assert "in-process (--workers auto)" in r.output


def test_a_sweep_smaller_than_the_workers_batches_is_spread_over_them():
    """Fewer chunks than workers: one chunk per worker (ceil(n / workers) variants, the
    variant order kept); a plan with enough chunks is left as it is."""
    from flexlink.distributed import plan_sweep, spread_over

    plan = plan_sweep(SPIN, {"beam.EI": np.linspace(1e4, 2e4, 5)}, t_end=T_END)
    assert plan.chunks == [[0, 1, 2, 3, 4]] and plan.pad == 8
    two = spread_over(plan, 2)
    assert two.chunks == [[0, 1, 2], [3, 4]] and two.batch_size == 3 and two.pad == 3
    assert two.chunk_values[1]["beam.EI"] == [plan.variants[3]["beam.EI"],
                                              plan.variants[4]["beam.EI"]]
    assert spread_over(plan, 9).chunks == [[k] for k in range(5)]
    assert spread_over(plan, 1) is plan and spread_over(two, 2) is two


@pytest.mark.slow
def test_a_small_sweep_runs_on_every_worker_and_equals_in_process(reference):
    """4 variants with the default batch size on 2 workers: 2 chunks of 2, same results."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as lc, Client(lc) as client:
        st = {}
        ds = sweep_file(SPIN, {"beam.EI": EI}, t_end=T_END, client=client, stats=st)
    assert st["n_chunks"] == 2 and ds.attrs["batch_size"] == 2
    _same(ds, reference(EI, T_END))


# --- a real cluster on loopback ------------------------------------------------------------
@pytest.fixture(scope="module")
def cluster():
    with start_local_cluster(2) as c:
        yield c


@pytest.mark.slow
def test_local_cluster_equals_in_process(cluster, reference):
    st = {}
    ds = sweep_file(SPIN, {"beam.EI": EI}, t_end=T_END, batch_size=2,
                    scheduler=cluster.scheduler_address, stats=st)
    _same(ds, reference(EI, T_END))
    assert st["failed_chunks"] == {} and st["n_chunks"] == 2
    assert os.getpid() not in st["chunk_pids"].values()        # really ran in the workers


@pytest.mark.slow
def test_worker_killed_mid_sweep(cluster, reference):
    from distributed import Client

    values = np.linspace(1e4, 2e4, 8)
    t_end = 4.0
    client = Client(cluster.scheduler_address)
    try:
        # both workers up (warm if the cluster test ran first: then the chunks are short)
        client.wait_for_workers(2, timeout=120)
        pids = client.run(os.getpid)                            # {worker address: pid}
        st, box = {}, {}

        def work():
            try:
                box["ds"] = sweep_file(SPIN, {"beam.EI": values}, t_end=t_end, batch_size=2,
                                       scheduler=cluster.scheduler_address, stats=st)
            except BaseException as exc:  # noqa: BLE001 - reported by the test below
                box["error"] = exc

        th = threading.Thread(target=work)
        th.start()
        victim = victim_keys = None
        deadline = time.monotonic() + 300
        while victim is None and time.monotonic() < deadline and th.is_alive():
            for addr, keys in client.processing().items():
                keys = [k for k in keys if "flexlink-sweep" in str(k)]
                if keys and addr in pids:
                    victim, victim_keys = addr, keys
                    break
            else:
                time.sleep(0.02)
        assert victim is not None, "no chunk was seen running on a worker"
        time.sleep(0.05)                                          # mid-chunk
        os.kill(pids[victim], signal.SIGKILL)
        th.join(600)
        assert not th.is_alive()
        assert "error" not in box, box.get("error")
    finally:
        client.close()
    ds = box["ds"]
    assert st["failed_chunks"] == {}
    # the chunks that were on the killed worker were re-run elsewhere
    chunks = [int(str(k).rsplit("-", 1)[1]) for k in victim_keys]
    assert any(st["chunk_pids"][c] != pids[victim] for c in chunks), (chunks, st, pids)
    # every variant exactly once, equal to the in-process result
    assert ds.sizes["variant"] == 8 and sorted(ds["variant"].values.tolist()) == list(range(8))
    _same(ds, reference(values, t_end))
