"""schemes(), load_scene, metrics against known values, sweeps and their results."""

import json
import os
import signal
import sys
import threading
import time

import numpy as np
import pytest

import grdf
from conftest import SCENES, run_cli, small_scene


def test_schemes_are_the_registry(grdf_cli):
    s = grdf.schemes()
    cli = [line.split()[0] for line in run_cli(grdf_cli, "schemes").stdout.splitlines()]
    assert [x["name"] for x in s] == cli
    by = {x["name"]: x for x in s}
    assert by["balance"]["parameters"] == {"t1": True} and by["balance"]["needs_pdfs"]
    assert by["power"]["parameters"] == {"beta": 2.0, "t1": True}
    assert by["extended-pt"]["parameters"] == {"w": 0.5}
    assert by["path-tracing"]["parameters"] == {}
    assert by["variance-aware"]["parameters"] == {"len": 6.0, "tile": 16.0}
    assert by["variance-aware"]["ranges"]["tile"] == (1.0, 1024.0)
    assert by["balance"]["ranges"] == {"t1": (False, True)}
    assert by["path-tracing"]["strategies"] == ["emitter_hits", "next_event"]
    assert by["variance-aware"]["learning"] and not by["balance"]["learning"]
    assert not by["optimal"]["unbiased"] and by["balance"]["unbiased"]
    assert all(x["description"] for x in s)


def test_load_scene_summary():
    s = grdf.load_scene(SCENES / "cornell-box.json")
    assert (s["width"], s["height"]) == (256, 256)
    assert len(s["hash"]) == 64 and s["shapes"] > 0 and len(s["emitters"]) == 1
    assert s["emitters"][0]["power"] > 0 and not s["has_delta_material"]
    b = grdf.load_scene(SCENES / "test-b.json")
    assert b["has_delta_material"] and len(b["emitters"]) == 2
    assert any(f.endswith("room.obj") for f in b["files"])
    f = grdf.load_scene(SCENES / "flux-squares.json")
    assert {x["name"] for x in f["sensors"]} == {"detector", "wall"}


def test_metrics_known_values():
    # As runner::metrics' own unit test: one pixel of four off by (+1, +0.1, -2).
    ref = np.tile(np.array([1.0, 0.0, 2.0], np.float32), (2, 2, 1))
    img = ref.copy()
    img[0, 1] = [2.0, 0.1, 0.0]
    assert grdf.metrics.mse(img, ref) == pytest.approx((1 + 0.01 + 4) / 12, rel=1e-6)
    rel = (1 / 1.01 + 0.01 / 0.01 + 4 / 4.01) / 12
    assert grdf.metrics.relmse(img, ref) == pytest.approx(rel, rel=1e-6)
    assert grdf.metrics.relmse(img, ref, eps=grdf.REL_MSE_EPSILON) == pytest.approx(rel, rel=1e-6)
    rel_01 = (1 / 1.1 + 0.01 / 0.1 + 4 / 4.1) / 12
    assert grdf.metrics.relmse(img, ref, eps=0.1) == pytest.approx(rel_01, rel=1e-6)
    # Fewer than 1000 pixels: nothing trimmed.
    assert grdf.metrics.relmse_trimmed(img, ref) == pytest.approx(rel, rel=1e-6)
    assert grdf.metrics.bias(img, ref) == pytest.approx((0.25, 0.025, -0.5), abs=1e-7)
    m = grdf.metrics.compute(img, ref)
    assert m["nonfinite"] == 0 and m["pixels"] == 4 and m["trimmed_pixels"] == 0


def test_metrics_of_identical_images_and_trimming():
    rng = np.random.default_rng(1)
    ref = rng.random((40, 50, 3), dtype=np.float32) + 0.5
    assert grdf.metrics.flip(ref, ref) == 0.0 and grdf.metrics.ssim(ref, ref) == 1.0
    assert grdf.metrics.relmse(ref, ref) == 0.0
    # 2000 pixels: 2 trimmed; two fireflies count in relMSE, not in the trimmed mean.
    img = ref * 1.5
    img[3, 4] = img[30, 40] = 100.0
    m = grdf.metrics.compute(img, ref)
    assert m["trimmed_pixels"] == 2 == grdf.metrics.trimmed_count(2000)
    assert m["rel_mse"] > 10 * m["rel_mse_trimmed"]
    e = ((0.5 * ref) ** 2 / (ref.astype(np.float64) ** 2 + 0.01))
    mask = np.ones((40, 50), bool)
    mask[3, 4] = mask[30, 40] = False
    assert m["rel_mse_trimmed"] == pytest.approx(e[mask].mean(), rel=1e-5)


def test_nonfinite_pixels_are_left_out():
    ref = np.ones((1, 3, 3), np.float32)
    img = np.full((1, 3, 3), 2.0, np.float32)
    img[0, 0, 0] = np.nan
    img[0, 1, 1] = np.inf
    m = grdf.metrics.compute(img, ref)
    assert (m["nonfinite"], m["pixels"]) == (2, 1) and m["mse"] == pytest.approx(1.0)


def test_relmse_of_a_render_against_its_cli_reference(tmp_path, grdf_cli):
    scene = small_scene(tmp_path, "cornell-box.json", 16, 16)
    run_cli(grdf_cli, "reference", scene, "--spp", 32, "--dir", tmp_path / "ref", "--float32")
    ref = grdf.read_exr(tmp_path / "ref" / f"{scene.stem}.exr")
    noisy = grdf.metrics.relmse(grdf.render(scene, spp=2, scheme="balance"), ref)
    less = grdf.metrics.relmse(grdf.render(scene, spp=16, scheme="balance"), ref)
    assert 0 < less < noisy


@pytest.fixture
def swept(tmp_path, grdf_cli):
    scene = small_scene(tmp_path, "cornell-box.json", 12, 12)
    run_cli(grdf_cli, "reference", scene, "--spp", 16, "--dir", tmp_path / "ref")
    exp = tmp_path / "tiny.json"
    exp.write_text(json.dumps({
        "name": "tiny", "scenes": [str(scene)], "schemes": ["path-tracing", "balance"],
        "budgets": {"spp": [1, 2]}, "seeds": 2, "reference_dir": str(tmp_path / "ref"),
    }))
    return exp, tmp_path / "out"


def test_sweep_shards_resume_and_results(swept):
    exp, out = swept
    first = grdf.sweep(exp, out=out, shard="1/2")
    assert first["experiment"] == "tiny" and first["ran"] == first["cells"] == 4
    second = grdf.sweep(exp, out=out, shard=(2, 2))
    assert second["ran"] == 4
    again = grdf.sweep(exp, out=out)
    assert again["ran"] == 0 and again["skipped"] == again["cells"] == 8
    assert not again["interrupted"]
    records = grdf.load_results(again["results"], dataframe=False)
    assert len(records) == 8
    assert {r["scheme"] for r in records} == {"path-tracing", "balance"}
    assert all(r["rel_mse"] > 0 and r["budget_kind"] == "spp" for r in records)


def test_load_results_dataframe_or_dicts(swept, monkeypatch):
    exp, out = swept
    res = grdf.sweep(exp, out=out)["results"]
    pandas = pytest.importorskip("pandas")
    df = grdf.load_results(res)
    assert isinstance(df, pandas.DataFrame) and len(df) == 8
    assert set(df["seed"]) == {0, 1} and df["rel_mse"].gt(0).all()
    # Without pandas: plain dicts.
    monkeypatch.setitem(sys.modules, "pandas", None)
    rows = grdf.load_results(res)
    assert isinstance(rows, list) and rows[0]["experiment"] == "tiny"
    with pytest.raises(ImportError):
        grdf.load_results(res, dataframe=True)


def test_incomplete_last_line_is_ignored_with_a_warning(swept):
    exp, out = swept
    res = grdf.sweep(exp, out=out)["results"]
    with open(res, "a") as f:
        f.write('{"experiment": "ti')
    with pytest.warns(UserWarning, match="incomplete last line"):
        rows = grdf.load_results(res, dataframe=False)
    assert len(rows) == 8


def test_ctrl_c_still_reaches_python_after_a_sweep(swept):
    # A sweep leaves Python's Ctrl-C handling as it was.
    exp, out = swept
    grdf.sweep(exp, out=out)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            grdf.render(exp.parent / "cornell-box-12x12.json", seconds=20)
    finally:
        timer.cancel()


def test_ctrl_c_stops_a_sweep_and_it_resumes(swept):
    # Cells of 20 CPU seconds each: Ctrl-C after 0.5 s stops the sweep after the current pass
    # with KeyboardInterrupt, long before a cell ends; the next call runs the whole grid.
    exp, out = swept
    spec = json.loads(exp.read_text())
    long = exp.parent / "long.json"
    long.write_text(json.dumps({**spec, "name": "long", "budgets": {"seconds": [20]}, "seeds": 1}))
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            grdf.sweep(long, out=out)
    finally:
        timer.cancel()
    assert time.monotonic() - t0 < 10
    spec["name"] = "after"
    again = exp.parent / "after.json"
    again.write_text(json.dumps(spec))
    s = grdf.sweep(again, out=out)
    assert s["ran"] == s["cells"] == 8 and not s["interrupted"]
