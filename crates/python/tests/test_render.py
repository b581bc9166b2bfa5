"""grdf.render: shapes, determinism, budgets, and equality with the CLI's output."""

import json

import numpy as np
import pytest

import grdf
from conftest import run_cli, small_scene


def test_shape_dtype_and_info(cornell16):
    img, info = grdf.render(cornell16, spp=2, info=True)
    assert img.shape == (12, 16, 3) and img.dtype == np.float32
    assert np.isfinite(img).all() and img.mean() > 0
    assert info["spp"] == 2 and info["width"] == 16 and info["height"] == 12
    assert info["scheme"] == "path-tracing" and info["command"] == "python"
    assert info["rays"]["total"] > 0 and info["samples_per_cpu_second"] > 0
    assert info["scene_hash"] == grdf.load_scene(cornell16)["hash"]
    assert np.allclose(info["mean_rgb"], img.reshape(-1, 3).mean(axis=0), rtol=1e-4)


def test_plain_call_returns_the_array(cornell16):
    img = grdf.render(str(cornell16), spp=1)
    assert isinstance(img, np.ndarray) and img.shape == (12, 16, 3)


def test_deterministic_and_thread_independent(cornell16):
    a = grdf.render(cornell16, spp=3, seed=7, threads=1, scheme="balance")
    b = grdf.render(cornell16, spp=3, seed=7, threads=2, scheme="balance")
    c = grdf.render(cornell16, spp=3, seed=8, threads=2, scheme="balance")
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_rays_budget_runs_whole_passes_until_reached(cornell16):
    one, info1 = grdf.render(cornell16, spp=1, info=True)
    per_pass = info1["rays"]["total"]
    img, info = grdf.render(cornell16, rays=3 * per_pass, info=True)
    assert info["rays"]["total"] >= 3 * per_pass
    # Whole passes: the same image as the spp render of that many passes.
    assert np.array_equal(img, grdf.render(cornell16, spp=info["spp"]))
    with pytest.raises(ValueError, match="one budget"):
        grdf.render(cornell16, spp=2, rays=1000)


def test_seconds_budget(cornell16):
    img, info = grdf.render(cornell16, seconds=0.05, info=True)
    assert info["spp"] >= 1 and info["cpu_seconds"] >= 0.05


def test_strategy_images_sum_to_the_image(cornell16):
    img, w, u = grdf.render(cornell16, spp=2, scheme="balance", max_depth=3,
                            strategies=True, strategy_depth=3)
    # Every (s, t) with s + t - 1 <= 3 segments; t >= 1.
    assert set(w) == set(u) == {(s, l + 1 - s) for l in range(1, 4) for s in range(l + 1)}
    assert all(a.shape == img.shape and a.dtype == np.float32 for a in w.values())
    # With max_depth = strategy_depth every estimate is in some strategy image.
    assert np.allclose(sum(w.values()), img, rtol=1e-4, atol=1e-6)
    # Balance weights are <= 1: weighted <= unweighted, strategy by strategy.
    assert all((w[k] <= u[k] + 1e-6).all() for k in w)


def test_info_and_strategies_together(cornell16):
    out = grdf.render(cornell16, spp=1, info=True, strategies=True, strategy_depth=2)
    assert len(out) == 4 and isinstance(out[1], dict) and (1, 2) in out[2] and (1, 2) in out[3]


@pytest.mark.parametrize(
    "scene,args",
    [
        ("cornell-box.json", dict(spp=3, seed=5, scheme="balance", max_depth=5)),
        ("test-b.json", dict(spp=2, seed=1, scheme="specularity:n0=30", sampler="independent")),
        ("test-b.json", dict(spp=2, seed=2, scheme="path-tracing", max_depth=3, roulette=False)),
        ("cornell-box.json", dict(spp=4, seed=0, scheme="variance-aware:tile=4", pilot=0.5)),
        ("cornell-box.json", dict(spp=2, seed=3, scheme="balance", roulette_depth=4)),
    ],
)
def test_equal_to_the_cli_exr(tmp_path, grdf_cli, scene, args):
    path = small_scene(tmp_path, scene, 20, 14)
    cli = [
        "render", path, "--spp", args["spp"], "--seed", args["seed"],
        "--scheme", args["scheme"], "--out", tmp_path / "cli.exr", "--threads", 2,
    ]
    if "max_depth" in args:
        cli += ["--max-depth", args["max_depth"]]
    if "sampler" in args:
        cli += ["--sampler", args["sampler"]]
    if args.get("roulette") is False:
        cli += ["--no-roulette"]
    if "pilot" in args:
        cli += ["--pilot", args["pilot"]]
    if "roulette_depth" in args:
        cli += ["--roulette-depth", args["roulette_depth"]]
    run_cli(grdf_cli, *cli)
    want = grdf.read_exr(tmp_path / "cli.exr")
    got, info = grdf.render(path, info=True, **args)
    assert got.shape == want.shape == (14, 20, 3)
    assert np.array_equal(got, want), f"max |diff| {np.abs(got - want).max()}"
    side = json.loads((tmp_path / "cli.json").read_text())
    for key in ("scene", "scene_hash", "scheme", "spp", "seed", "max_depth", "russian_roulette",
                "roulette_depth", "sampler", "width", "height", "rays", "lost", "learning"):
        assert info.get(key) == side.get(key), key
    assert np.array_equal(np.float32(info["mean_rgb"]), np.float32(side["mean_rgb"]))
    assert set(info) == set(side)


def test_strategy_images_equal_to_the_cli(tmp_path, grdf_cli):
    path = small_scene(tmp_path, "cornell-box.json", 12, 10)
    run_cli(grdf_cli, "render", path, "--spp", 2, "--scheme", "balance", "--out",
            tmp_path / "o.exr", "--strategies", tmp_path / "st", "--strategy-depth", 3)
    _, w, u = grdf.render(path, spp=2, scheme="balance", strategies=True, strategy_depth=3)
    for (s, t), img in w.items():
        assert np.array_equal(img, grdf.read_exr(tmp_path / "st" / f"s{s}_t{t}_weighted.exr"))
        assert np.array_equal(u[s, t], grdf.read_exr(tmp_path / "st" / f"s{s}_t{t}_unweighted.exr"))


def test_exr_roundtrip(tmp_path):
    img = np.random.default_rng(0).random((5, 7, 3), dtype=np.float32) * 10
    grdf.write_exr(tmp_path / "a.exr", img)
    assert np.array_equal(grdf.read_exr(tmp_path / "a.exr"), img)
    grdf.write_exr(tmp_path / "h.exr", img, half=True)
    assert np.allclose(grdf.read_exr(tmp_path / "h.exr"), img, rtol=1e-3)
