"""Bad input raises Python exceptions with the library's message (file and field)."""

import json
import math

import numpy as np
import pytest

import grdf


def test_missing_scene_is_file_not_found(tmp_path):
    missing = tmp_path / "nope.json"
    with pytest.raises(FileNotFoundError, match="nope.json"):
        grdf.render(missing, spp=1)
    with pytest.raises(FileNotFoundError, match="nope.json"):
        grdf.load_scene(missing)
    with pytest.raises(FileNotFoundError, match="nope.exr"):
        grdf.read_exr(tmp_path / "nope.exr")
    with pytest.raises(FileNotFoundError, match="nope.jsonl"):
        grdf.load_results(tmp_path / "nope.jsonl")
    with pytest.raises(FileNotFoundError, match="nope-exp.json"):
        grdf.sweep(tmp_path / "nope-exp.json", out=tmp_path / "out")


def test_malformed_scene_names_file_and_field(tmp_path, cornell16):
    spec = json.loads(cornell16.read_text())
    spec["materials"]["white"]["albedo"] = [0.5, 1.5, 0.5]
    bad = tmp_path / "bad-albedo.json"
    bad.write_text(json.dumps(spec))
    with pytest.raises(grdf.GrdfError, match=r"bad-albedo\.json: field `materials\.white\.albedo`"):
        grdf.load_scene(bad)
    with pytest.raises(ValueError, match="materials.white.albedo"):  # GrdfError is a ValueError
        grdf.render(bad, spp=1)
    syntax = tmp_path / "syntax.json"
    syntax.write_text('{"camera": {')
    with pytest.raises(grdf.GrdfError, match="syntax.json"):
        grdf.load_scene(syntax)
    spec = json.loads(cornell16.read_text())
    spec["shapes"][0]["colour"] = 1
    unknown = tmp_path / "unknown-field.json"
    unknown.write_text(json.dumps(spec))
    with pytest.raises(grdf.GrdfError, match=r"unknown-field\.json: field `shapes\[0\]"):
        grdf.load_scene(unknown)
    with pytest.raises(grdf.GrdfError, match="cannot read scene file"):
        grdf.load_scene(tmp_path)  # a folder


def test_nan_in_a_scene_is_refused(tmp_path, cornell16):
    text = cornell16.read_text()
    spec = json.loads(text)
    spec["camera"]["fov_deg"] = "NaN"
    bad = tmp_path / "nan.json"
    bad.write_text(json.dumps(spec))
    with pytest.raises(grdf.GrdfError, match=r"nan\.json: field `camera\.fov_deg`"):
        grdf.load_scene(bad)


def test_unknown_scheme_and_bad_parameters(cornell16):
    with pytest.raises(grdf.GrdfError, match="unknown weight scheme `nosuch`"):
        grdf.render(cornell16, spp=1, scheme="nosuch")
    with pytest.raises(grdf.GrdfError, match=r"power:beta=x.*not a number"):
        grdf.render(cornell16, spp=1, scheme="power:beta=x")
    with pytest.raises(grdf.GrdfError, match="out of range"):
        grdf.render(cornell16, spp=1, scheme="extended-pt:w=2")
    with pytest.raises(TypeError, match="raw_weights"):
        grdf.render(cornell16, spp=1, scheme=42)


@pytest.mark.parametrize(
    "kwargs,exc,match",
    [
        (dict(spp=0), ValueError, "spp=0"),
        (dict(spp=-3), ValueError, "spp=-3"),
        (dict(spp=2.5), ValueError, "whole number"),
        (dict(spp=math.nan), ValueError, "whole number"),
        (dict(spp="4"), TypeError, "whole number"),
        (dict(spp=True), TypeError, "whole number"),
        (dict(rays=0), ValueError, "rays=0"),
        (dict(seconds=math.nan), ValueError, "seconds=nan"),
        (dict(seconds=-1), ValueError, "seconds=-1"),
        (dict(max_depth=0), ValueError, "max_depth 0: must be"),
        (dict(max_depth=-2), ValueError, "max_depth -2: must be"),
        (dict(roulette=False), ValueError, "roulette=False needs max_depth"),
        (dict(roulette_depth=0), ValueError, "roulette_depth 0: must be"),
        (dict(roulette_depth=-1), ValueError, "roulette_depth=-1"),
        (dict(roulette_depth=3, roulette=False, max_depth=4), ValueError, "contradict"),
        (dict(sampler="halton"), ValueError, "unknown sampler `halton`"),
        (dict(sampler="zsobol", rays=10000), ValueError, "zsobol .* needs a budget in spp"),
        (dict(pilot=math.nan), ValueError, "pilot NaN: must be"),
        (dict(pilot=1.0), ValueError, "pilot 1: must be"),
        (dict(seed=-1), ValueError, "seed=-1"),
        (dict(threads=-1), ValueError, "threads=-1"),
        (dict(strategies=True, strategy_depth=0), ValueError, "strategy_depth 0: must be"),
    ],
)
def test_bad_arguments(cornell16, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        grdf.render(cornell16, **kwargs)


def test_bad_scene_argument_type():
    with pytest.raises(TypeError, match="expected a path"):
        grdf.render(3.5, spp=1)


def test_metrics_bad_input():
    a = np.ones((4, 4, 3), np.float32)
    with pytest.raises(ValueError, match="image is 4x4 but the reference is 5x4"):
        grdf.metrics.relmse(a, np.ones((4, 5, 3)))
    ref = a.copy()
    ref[1, 2, 0] = np.nan
    with pytest.raises(ValueError, match="the reference has 1 non-finite pixel"):
        grdf.metrics.relmse(a, ref)
    with pytest.raises(ValueError, match=r"shape \(height, width, 3\)"):
        grdf.metrics.mse(np.ones((4, 4)), a)
    for eps in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="eps=.*must be a positive number"):
            grdf.metrics.relmse(a, a, eps=eps)


def test_bad_results_file_names_line(tmp_path):
    p = tmp_path / "r.jsonl"
    p.write_text('{"not": "a record"}\n')
    with pytest.raises(grdf.GrdfError, match=r"r\.jsonl:1: not a grdf result record"):
        grdf.load_results(p)


def test_bad_experiment_and_shard(tmp_path):
    exp = tmp_path / "e.json"
    exp.write_text(json.dumps({"scenes": [], "schemes": ["balance"], "budgets": {"spp": [1]},
                               "seeds": 1}))
    with pytest.raises(grdf.GrdfError, match="e.json"):
        grdf.sweep(exp, out=tmp_path / "o")
    with pytest.raises(ValueError, match="shard=`3/2`"):
        grdf.sweep(exp, out=tmp_path / "o", shard="3/2")
    with pytest.raises(ValueError, match="shard=`0/2`"):
        grdf.sweep(exp, out=tmp_path / "o", shard=(0, 2))
