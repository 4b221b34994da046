"""The interactive HTML page in headless Chromium, and `flexlink run -o` under SIGKILL (the
results file is always either the previous complete file or a complete new one)."""
import html
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from flexlink.cli import app
from flexlink.io.netcdf import load_results, write_results

EXAMPLE = Path(__file__).parents[2] / "examples" / "spin_up_beam.toml"
CHROMIUM = "/usr/bin/chromium"
BASE_T_END, NEW_T_END = "0.3", "0.2"


def _flexlink_cmd():
    exe = shutil.which("flexlink")
    return [exe] if exe else [sys.executable, "-m", "flexlink.cli"]


def _run_cmd(out, t_end):
    return _flexlink_cmd() + ["run", str(EXAMPLE), "--t-end", t_end, "--quiet", "-o", str(out)]


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """A complete results file of the spin-up beam (t_end = 0.3 s)."""
    out = tmp_path_factory.mktemp("base") / "out.nc"
    r = subprocess.run(_run_cmd(out, BASE_T_END), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


# --- the HTML page in headless Chromium ---------------------------------------------------------
def _find_chromium():
    """The Chromium executable: /usr/bin/chromium, else `chromium` on PATH, else None."""
    return CHROMIUM if os.path.exists(CHROMIUM) else shutil.which("chromium")


def _chromium_required() -> bool:
    """Where a missing Chromium fails instead of skipping: CI (CI=true) and .ci/run
    (FLEXLINK_REQUIRE_CHROMIUM=1)."""
    def on(name):
        return os.environ.get(name, "").strip().lower() not in ("", "0", "false", "no")

    return os.environ.get("CI", "").strip().lower() == "true" or on("FLEXLINK_REQUIRE_CHROMIUM")


def _chromium():
    exe = _find_chromium()
    if not exe:
        why = ("chromium is not installed (needed to check the HTML page in a headless "
               "browser): install it with `apt-get update && apt-get install -y chromium` "
               "(Debian/Ubuntu; .ci/run does this)")
        if _chromium_required():   # CI=true or FLEXLINK_REQUIRE_CHROMIUM=1: never skipped
            pytest.fail(why + "; required here (CI=true or FLEXLINK_REQUIRE_CHROMIUM=1)")
        pytest.skip(why)
    return exe


@pytest.mark.parametrize("env,outcome", [
    ({}, "skip"), ({"CI": "true"}, "fail"), ({"FLEXLINK_REQUIRE_CHROMIUM": "1"}, "fail"),
    ({"CI": "false"}, "skip"), ({"FLEXLINK_REQUIRE_CHROMIUM": "0"}, "skip")])
def test_missing_chromium_skips_with_a_reason_unless_required(monkeypatch, env, outcome):
    monkeypatch.delenv("CI", raising=False)
    monkeypatch.delenv("FLEXLINK_REQUIRE_CHROMIUM", raising=False)
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    monkeypatch.setattr(os.path, "exists", lambda p: False if p == CHROMIUM else True)
    monkeypatch.setattr(shutil, "which", lambda name: None)
    expected = pytest.skip.Exception if outcome == "skip" else pytest.fail.Exception
    with pytest.raises(expected, match="apt-get install -y chromium"):
        _chromium()


def test_chromium_is_found_on_path(monkeypatch):
    monkeypatch.setattr(os.path, "exists", lambda p: False if p == CHROMIUM else True)
    monkeypatch.setattr(shutil, "which", lambda name: "/opt/bin/chromium" if name == "chromium"
                        else None)
    assert _chromium() == "/opt/bin/chromium"


def _chrome(exe, profile, *args):
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run",
           "--disable-dev-shm-usage", f"--user-data-dir={profile}", "--enable-logging=stderr",
           "--v=0", "--window-size=760,800", *args]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    errors = [ln for ln in r.stderr.splitlines()
              if re.search(r"Uncaught|CONSOLE.*(error|Error)|:ERROR:CONSOLE", ln)]
    return r, errors


def _png_stats(path):
    from PIL import Image

    im = np.asarray(Image.open(path).convert("RGB"))
    colours = np.unique(im.reshape(-1, 3), axis=0).shape[0]
    non_white = float(np.mean(np.any(im < 245, axis=-1)))
    return im, colours, non_white


def test_html_page_in_headless_chromium(base, tmp_path):
    exe = _chromium()
    page = tmp_path / "page.html"
    r = CliRunner().invoke(app, ["html", str(base), "-o", str(page), "--title", "spin-up test"])
    assert r.exit_code == 0, r.output
    text = page.read_text()
    assert "<script src" not in text and "http://" not in text and "https://" not in text
    assert 'type="range"' in text and not list(tmp_path.glob(".page.html*"))
    n_t = load_results(base).sizes["time"]
    last = n_t - 1
    shots, doms = {}, {}
    for k in (0, last):
        url = f"{page.as_uri()}#frame={k}"
        png = tmp_path / f"shot{k}.png"
        r, errors = _chrome(exe, tmp_path / "profile", f"--screenshot={png}", url)
        assert png.exists(), r.stderr[-2000:]
        assert not errors, errors
        r, errors = _chrome(exe, tmp_path / "profile", "--dump-dom", url)
        assert r.returncode == 0, r.stderr[-2000:]
        assert not errors, errors
        doms[k] = r.stdout
        shots[k] = _png_stats(png)
    for k, dom in doms.items():
        assert 'data-status="ok"' in dom, dom[-3000:]
        assert re.search(r'id="status"[^>]*></div>', dom), "the status shows text: " + dom[-3000:]
        # the plotted output is the beam's tip deflection, drawn at a stated deformation scale
        assert 'data-series="beam_tip_transverse"' in dom and "beam_tip_transverse = " in dom
        assert float(re.search(r'data-scale="([^"]+)"', dom).group(1)) >= 1
        assert f'data-frame="{k}"' in dom
        assert re.search(rf'id="slider"[^>]*value="{k}"', dom), dom[-3000:]
        assert f"frame {k} / {last}" in dom
    t_last = float(load_results(base)["time"][-1])
    assert f"t = {t_last:.5g}"[:8] in doms[last]
    for im, colours, non_white in shots.values():
        assert colours > 50 and non_white > 0.02, (colours, non_white)
    diff = np.mean(np.any(shots[0][0] != shots[last][0], axis=-1))
    assert diff > 1e-3, f"frames 0 and {last} look the same ({diff:.2e} of pixels differ)"

    # a script error is reported in the DOM (the check above is not vacuous)
    bad = tmp_path / "bad.html"
    bad.write_text(text.replace('id="flexlink-data">{', 'id="flexlink-data">{oops'))
    r, _ = _chrome(exe, tmp_path / "profile", "--dump-dom", bad.as_uri())
    assert 'data-status="error"' in r.stdout


@pytest.mark.slow  # heavy compile: run by .ci/run's slow pass, out of the default run
def test_html_page_of_a_mechanism_with_rigid_bodies_and_a_guide(tmp_path):
    """The slider-crank's page (crank, elastic rod, slider block on a ground guide) renders
    without console errors and plots the rod's transverse deflection by default (its chord
    reference fixes the tip, so a node that moves), not the tip's axial noise."""
    exe = _chromium()
    import flexlink as fl
    from flexlink.library import slider_crank
    from flexlink.results.dataset import to_dataset
    from flexlink.viz.html import write_html

    mech = slider_crank(elements=4)
    ds = to_dataset(fl.simulate(mech.compile(), 2e-3, 1e-5, save_every=20), mech)
    page = write_html(ds, tmp_path / "crank.html")
    png = tmp_path / "crank.png"
    r, errors = _chrome(exe, tmp_path / "profile", f"--screenshot={png}", page.as_uri())
    assert png.exists() and not errors, (errors, r.stderr[-2000:])
    r, errors = _chrome(exe, tmp_path / "profile", "--dump-dom", f"{page.as_uri()}#frame=5")
    assert r.returncode == 0 and not errors, errors
    assert 'data-status="ok"' in r.stdout and 'data-frame="5"' in r.stdout, r.stdout[-3000:]
    assert re.search(r'data-series="rod_transverse\[\d\]"', r.stdout), r.stdout[-3000:]
    assert float(re.search(r'data-scale="([^"]+)"', r.stdout).group(1)) > 1
    _, colours, non_white = _png_stats(png)
    assert colours > 50 and non_white > 0.02, (colours, non_white)


# --- the page's variable selector ----------------------------------------------------------------
def _page_blob(page):
    """The data embedded in a page (its JSON block)."""
    text = Path(page).read_text()
    return json.loads(re.search(r'id="flexlink-data">(.*?)</script>', text, re.S).group(1))


def _probe(exe, tmp_path, page, actions, url_hash=""):
    """Run the JavaScript `actions` (a function body with `page` = window.flexlinkPage, `sel`
    = the variable selector, `snap()` = the page's state now) after the page's own script in
    headless Chromium; returns the JSON that `actions` returns."""
    script = ("<script>(function () { var page = window.flexlinkPage, "
              "sel = document.getElementById('vars'), plot = document.getElementById('plot');"
              "function snap() { return {selected: page.selected, series: page.series, "
              "panels: page.panels, variant: page.variant, frame: page.frame, "
              "png: plot.toDataURL().length + ':' + plot.toDataURL().slice(-64)}; }"
              "function choose(names) { Array.prototype.forEach.call(sel.options, function (o) {"
              " o.selected = names.indexOf(o.value) >= 0; });"
              " sel.dispatchEvent(new Event('change')); }"
              "var out = (function () {" + actions + "})();"
              "var pre = document.createElement('pre'); pre.id = 'probe';"
              "pre.textContent = JSON.stringify(out); document.body.appendChild(pre); })();"
              "</script>")
    probe = Path(tmp_path) / ("probe_" + Path(page).name)
    probe.write_text(Path(page).read_text().replace("</body>", script + "</body>"))
    r, errors = _chrome(exe, Path(tmp_path) / "profile", "--dump-dom", probe.as_uri() + url_hash)
    assert r.returncode == 0 and not errors, (errors, r.stderr[-2000:])
    assert 'data-status="ok"' in r.stdout, r.stdout[-3000:]
    m = re.search(r'<pre id="probe">(.*?)</pre>', r.stdout, re.S)
    assert m, r.stdout[-3000:]
    return json.loads(html.unescape(m.group(1))), r.stdout


def test_html_page_embeds_the_time_variables_with_units(base, tmp_path):
    """The page carries every variable over time (plain, per node/element, [K, L]) with its
    unit, the data packed as float32; two --variable give the initial selection; a variable
    over the page's limit is left out with a note naming it."""
    from flexlink.viz.html import page_data
    from flexlink.viz.html_series import unpack

    ds = load_results(base)
    page = tmp_path / "vars.html"
    r = CliRunner().invoke(app, ["html", str(base), "-o", str(page), "--variable",
                                 "beam_transverse[-1]", "--variable", "hub_angle"])
    assert r.exit_code == 0, r.output
    data = _page_blob(page)
    assert data["selected"] == ["beam_transverse[8]", "hub_angle"]
    assert data["series"]["name"] == "beam_transverse[8]" and data["note"] == ""
    listed = {e["name"]: e for e in data["variables"]}
    over_time = [n for n in ds.data_vars if "time" in ds[n].dims and ds[n].ndim <= 3]
    assert sorted(listed) == sorted(over_time) and "beam_sigma_envelope" not in listed
    for n in over_time:
        assert listed[n]["units"] == ds[n].attrs["units"], n
        assert listed[n]["shape"] == list(ds[n].shape[1:]), n
    assert listed["beam_transverse"]["dims"] == ["beam_node"]
    assert listed["beam_pose"]["units_each"] == ["m", "m", "rad"]
    assert listed["hub_angle"]["units"] == "rad" and listed["hub_angle"]["shape"] == []
    n_t = ds.sizes["time"]
    tr = unpack(data["packed"]["beam_transverse"], (n_t, 9))
    np.testing.assert_allclose(tr, ds["beam_transverse"].values, rtol=1e-6, atol=1e-30)
    assert np.ptp(tr[:, 8]) > 1e-6
    pose = unpack(data["packed"]["beam_node_pose"], (n_t, 9, 3))
    np.testing.assert_allclose(pose, ds["beam_node_pose"].values, rtol=1e-6, atol=1e-30)
    # over the limit: the selected variable is kept, the indexed ones that do not fit are not
    small = page_data(ds, variable=["beam_rotation[2]"], max_values=40 * n_t)
    kept = {e["name"] for e in small["variables"]}
    assert "beam_rotation" in kept and "hub_angle" in kept and "beam_node_pose" not in kept
    assert sorted(small["packed"]) == sorted(kept)
    assert "beam_node_pose" in small["note"] and "--variable" in small["note"]
    # a name the file lacks, or one without its index: exit 2 saying what is known / to give
    for spec, says in (("nope", "no variable 'nope'"), ("beam_transverse", "pick one")):
        r = CliRunner().invoke(app, ["html", str(base), "-o", str(tmp_path / "x.html"),
                                     "--variable", spec])
        assert r.exit_code == 2 and says in r.output, r.output


def test_html_page_plots_the_variables_picked_in_it(base, tmp_path):
    """Picking other variables in the page's selector redraws the plot with their values (one
    panel per unit, the time marker kept); the filter shows only the matching entries."""
    exe = _chromium()
    ds = load_results(base)
    page = tmp_path / "pick.html"
    r = CliRunner().invoke(app, ["html", str(base), "-o", str(page)])
    assert r.exit_code == 0, r.output
    out, dom = _probe(exe, tmp_path, page, """
        var before = snap();
        choose(["hub_angle", "beam_rotation[4]"]); page.show(7);
        var one_unit = snap();
        choose(["hub_speed", "hub_angle"]);
        var two_units = snap();
        var filt = document.getElementById('varfilter');
        filt.value = 'reaction'; filt.dispatchEvent(new Event('input'));
        var shown = Array.prototype.filter.call(sel.options, function (o) {
          return !o.hidden; }).map(function (o) { return o.value; });
        choose(["hub_angle", "beam_rotation[4]"]);
        return {before: before, one_unit: one_unit, two_units: two_units, shown: shown};
    """, "#frame=3")
    before, one, two = out["before"], out["one_unit"], out["two_units"]
    assert before["selected"] == ["beam_tip_transverse"] and before["frame"] == 3
    np.testing.assert_allclose(before["series"][0]["v"], ds["beam_tip_transverse"].values,
                               rtol=1e-6, atol=1e-30)
    assert one["selected"] == ["hub_angle", "beam_rotation[4]"] and one["frame"] == 7
    got = {s["name"]: s for s in one["series"]}
    np.testing.assert_allclose(got["hub_angle"]["v"], ds["hub_angle"].values, rtol=1e-6,
                               atol=1e-30)
    np.testing.assert_allclose(got["beam_rotation[4]"]["v"], ds["beam_rotation"].values[:, 4],
                               rtol=1e-6, atol=1e-30)
    assert got["hub_angle"]["units"] == "rad" and np.ptp(got["hub_angle"]["v"]) > 0
    assert [p["names"] for p in one["panels"]] == [["hub_angle", "beam_rotation[4]"]]
    assert one["png"] != before["png"], "the plot was not redrawn"
    # hub_angle, picked before, keeps its place (and colour); the new pick comes after it
    assert [(p["units"], p["names"]) for p in two["panels"]] == [("rad", ["hub_angle"]),
                                                               ("rad/s", ["hub_speed"])]
    np.testing.assert_allclose(two["series"][1]["v"], ds["hub_speed"].values, rtol=1e-6,
                               atol=1e-30)
    assert out["shown"] and all("reaction" in v for v in out["shown"])
    assert len(out["shown"]) == len([n for n in ds.data_vars if "reaction" in n])
    # the DOM state follows the last pick and the frame it was shown at
    assert 'data-series="hub_angle; beam_rotation[4]"' in dom and 'data-frame="7"' in dom
    assert 'data-panels="1"' in dom and "hub_angle = " in dom and "beam_rotation[4] = " in dom


# --- SIGKILL during `flexlink run -o` -----------------------------------------------------------
def _strays(folder):
    return sorted(p.name for p in folder.iterdir() if p.name != "out.nc")


def _check_after_kill(out, old):
    """The file at `out` is the old complete file or a complete new one; returns it."""
    ds = load_results(out)
    if ds.identical(old):
        return ds, "old"
    assert ds.attrs["completed"] == 1
    assert float(ds["time"][-1]) == pytest.approx(float(NEW_T_END))
    assert np.isfinite(ds["beam_tip_transverse"].values).all()
    return ds, "new"


def test_sigkill_leaves_old_or_complete_new_results(base, tmp_path):
    out = tmp_path / "out.nc"
    shutil.copy(base, out)
    old = load_results(out)
    outcomes = []
    for when in (1.0, 3.0, "writing"):
        proc = subprocess.Popen(_run_cmd(out, NEW_T_END), stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        try:
            if when == "writing":   # kill as soon as the temp file of the results appears
                t0 = time.monotonic()
                seen = False
                while proc.poll() is None and time.monotonic() - t0 < 240:
                    if any(n.startswith(".out.nc.") for n in os.listdir(tmp_path)):
                        seen = True
                        break
                    time.sleep(0.0005)
            else:
                time.sleep(when)
                assert proc.poll() is None, "the run ended before the kill; use a longer run"
            proc.send_signal(signal.SIGKILL)
        finally:
            proc.kill()
            proc.wait(timeout=30)
        ds, which = _check_after_kill(out, old)
        strays = _strays(tmp_path)
        if when != "writing":
            assert which == "old" and not strays, (which, strays)
        else:
            # killed mid-write: the temp file cannot be removed by the killed process, but it is
            # hidden and not named like a results file (never *.nc)
            for s in strays:
                assert re.fullmatch(r"\.out\.nc\.[^/]+\.tmp", s), strays
                assert not s.endswith(".nc")
        outcomes.append((when, which, strays, seen if when == "writing" else None))
        old = ds
    print("SIGKILL outcomes:", outcomes)
    # the next write to the same path removes the temp file a killed writer left behind
    write_results(old, out)
    assert not _strays(tmp_path), _strays(tmp_path)
    assert load_results(out)["time"].size == old["time"].size


def test_html_page_of_a_sweep_file_has_a_variant_selector(tmp_path):
    """A sweep file's page carries every variant: `#variant=K&frame=J` (or the selector)
    shows variant K, its label and its own series, at one deformation scale for all."""
    exe = _chromium()
    sweep_nc, page = tmp_path / "sweep.nc", tmp_path / "sweep.html"
    runner = CliRunner()
    r = runner.invoke(app, ["sweep", str(EXAMPLE), "--values", "beam.EI=1.4e4,3.0e4",
                            "--t-end", "0.04", "-o", str(sweep_nc), "--quiet"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["html", str(sweep_nc), "-o", str(page)])
    assert r.exit_code == 0, r.output
    ds = load_results(sweep_nc)
    doms = {}
    for k in (0, 1):
        r, errors = _chrome(exe, tmp_path / "profile", "--dump-dom",
                            f"{page.as_uri()}#variant={k}&frame=3")
        assert r.returncode == 0 and not errors, (errors, r.stderr[-2000:])
        doms[k] = r.stdout
    for k, dom in doms.items():
        assert 'data-status="ok"' in dom, dom[-3000:]
        assert f'data-variant="{k}"' in dom and 'data-variants="2"' in dom, dom[-3000:]
        assert 'data-frame="3"' in dom
        ei = float(ds["beam.EI"].values[k])
        assert f"variant {k}: beam.EI = {ei:.4g}" in dom
        # the label's value is the variant's own tip deflection at that frame's time
        v = re.search(r"beam_tip_transverse = ([-0-9.e]+) m", dom)
        t = float(re.search(r'data-time="([^"]+)"', dom).group(1))
        j = int(np.argmin(np.abs(ds["time"].values - t)))
        assert float(v.group(1)) == pytest.approx(float(ds["beam_tip_transverse"].values[k, j]),
                                                  rel=1e-4, abs=1e-12)
    assert re.search(r'data-scale="([^"]+)"', doms[0]).group(1) == \
        re.search(r'data-scale="([^"]+)"', doms[1]).group(1)
    picker = re.search(r'<select id="variant".*?</select>', doms[0], re.S).group(0)
    assert picker.count("<option") == 2
    # the variable selector works with the variant picker: the picked series stay picked and
    # show the new variant's values
    out, _ = _probe(exe, tmp_path, page, """
        choose(["beam_transverse[6]", "hub_speed"]);
        var first = snap(), picker = document.getElementById('variant');
        picker.value = '1'; picker.dispatchEvent(new Event('change'));
        return {first: first, second: snap()};
    """, "#variant=0&frame=3")
    for k, state in enumerate((out["first"], out["second"])):
        assert state["variant"] == k and state["frame"] == 3
        assert state["selected"] == ["hub_speed", "beam_transverse[6]"]     # the list's order
        got = {s["name"]: s["v"] for s in state["series"]}
        np.testing.assert_allclose(got["beam_transverse[6]"],
                                   ds["beam_transverse"].values[k, :, 6], rtol=1e-6, atol=1e-30)
        np.testing.assert_allclose(got["hub_speed"], ds["hub_speed"].values[k], rtol=1e-6,
                                   atol=1e-30)
    first, second = ({s["name"]: s["v"] for s in out[w]["series"]} for w in ("first", "second"))
    assert first["beam_transverse[6]"] != second["beam_transverse[6]"]     # EI differs
