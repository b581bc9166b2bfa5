"""Weight schemes written in Python: equal to their Rust twins, what they see of a path, errors
raised cleanly, the weight audit on them, and Ctrl-C."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import grdf
from conftest import small_scene


class Balance:
    """Veach's balance heuristic: w_i proportional to p_i."""

    strategies = "all"
    needs_pdfs = True

    def raw_weights(self, path):
        return path.rel_pdf


class PathTracing:
    """All weight on next-event estimation (1, t), else on the emitter hit (0, t)."""

    strategies = ["emitter_hits", "next_event"]
    needs_pdfs = False

    def raw_weights(self, path):
        raw = [0.0] * (path.n + 1)
        raw[1 if path.valid[1] else 0] = 1.0
        return raw


class Specularity:
    """The paper's specularity weights (crates/transport/src/schemes/specularity.rs)."""

    strategies = ["emitter_hits", "next_event", "connections"]
    needs_pdfs = False

    def __init__(self, n0=10.0):
        self.n0 = n0

    def raw_weights(self, path):
        n, valid = path.n, path.valid
        raw = [0.0] * (n + 1)
        mass = 1.0
        for i in range(n - 2, 0, -1):
            if valid[i]:
                sigma = path.specularity(i, self.n0)
                raw[i] = (1.0 - sigma) * mass
                mass *= sigma
        raw[0] = mass
        return raw


def assert_close(a, b):
    # 1e-5 per pixel, relative to the pixel (absolute near black).
    err = np.abs(a - b) / np.maximum(np.abs(b), 1e-3)
    assert err.max() <= 1e-5, f"largest per-pixel error {err.max():e}"


@pytest.mark.parametrize("scene", ["cornell-box.json", "test-b.json"])
def test_balance_in_python_equals_balance(tmp_path, scene):
    path = small_scene(tmp_path, scene, 20, 16)
    want = grdf.render(path, spp=3, seed=4, scheme="balance")
    got, info = grdf.render(path, spp=3, seed=4, scheme=Balance(), info=True)
    assert info["scheme"] == "python:Balance" and info["threads"] == 1  # one worker by default
    assert_close(got, want)


def test_path_tracing_in_python_equals_path_tracing(testb16):
    assert_close(grdf.render(testb16, spp=4, scheme=PathTracing()),
                 grdf.render(testb16, spp=4, scheme="path-tracing"))


def test_specularity_in_python_reads_sigma(testb16):
    # test-b has a glossy Phong floor (0 < sigma < 1), a mirror and a glass sphere.
    assert_close(grdf.render(testb16, spp=4, scheme=Specularity(30.0)),
                 grdf.render(testb16, spp=4, scheme="specularity:n0=30"))


def test_what_a_scheme_sees(testb16):
    seen = []

    class Recorder(Balance):
        name = "recorder"

        def raw_weights(self, path):
            if len(seen) < 3000:
                seen.append((path.n, path.s, path.valid, path.rel_pdf, path.delta, path.kinds,
                             [path.bsdf(j) for j in range(path.n)],
                             [path.specularity(j) for j in range(path.n)]))
            return path.rel_pdf

    info = grdf.render(testb16, spp=1, scheme=Recorder(), info=True)[1]
    assert info["scheme"] == "recorder" and seen
    deltas = 0
    for n, s, valid, rel, delta, kinds, bsdfs, sigma in seen:
        assert len(valid) == len(rel) == n + 1 and len(delta) == len(kinds) == n
        assert 0 <= s < n and valid[s] and not valid[n] and rel[s] == 1.0
        # x0 is on an emitter: a light-subpath vertex, or (s = 0) the eye subpath's hit.
        assert kinds[0] == ("light" if s >= 1 else "surface") and kinds[-1] == "camera"
        assert set(kinds[1:-1]) <= {"surface"}
        assert bsdfs[0] is None and bsdfs[-1] is None
        for j in range(1, n - 1):
            assert bsdfs[j]["delta"] == delta[j]
            assert sigma[j] == (1.0 if delta[j] else sigma[j]) and 0.0 <= sigma[j] <= 1.0
            deltas += delta[j]
        # A strategy is invalid where a connection would end on a delta vertex.
        for i in range(1, n - 1):
            if delta[i] or delta[i - 1] and i > 1:
                assert not valid[i]
    assert deltas > 0, "test-b's mirror and glass should show up as delta vertices"


def test_path_has_no_densities_unless_asked(cornell16):
    seen = []

    class NoPdfs(PathTracing):
        def raw_weights(self, path):
            seen.append(path.rel_pdf)
            with pytest.raises(IndexError):
                path.bsdf(path.n)
            return super().raw_weights(path)

    grdf.render(cornell16, spp=1, scheme=NoPdfs())
    assert seen and all(r is None for r in seen)


def test_exception_in_raw_weights_is_raised_and_stops_the_render(cornell16):
    class Boom(Balance):
        calls = 0

        def raw_weights(self, path):
            Boom.calls += 1
            if Boom.calls == 50:
                raise ZeroDivisionError("boom at call 50")
            return path.rel_pdf

    t = time.perf_counter()
    with pytest.raises(ZeroDivisionError, match="boom at call 50"):
        grdf.render(cornell16, spp=100000, scheme=Boom(), threads=2)
    # Stopped after the pass it failed in; no call of Python after the failure.
    assert time.perf_counter() - t < 10 and Boom.calls == 50


@pytest.mark.parametrize(
    "ret,exc,match",
    [
        (lambda p: [1.0] * p.n, ValueError, r"returned \d+ values .* expected n \+ 1"),
        (lambda p: "abc", TypeError, "sequence of numbers"),
        (lambda p: None, TypeError, "sequence of numbers"),
    ],
)
def test_malformed_raw_weights(cornell16, ret, exc, match):
    class Bad:
        strategies = "all"
        needs_pdfs = False

        def raw_weights(self, path):
            return ret(path)

    with pytest.raises(exc, match=match):
        grdf.render(cornell16, spp=4, scheme=Bad())


def test_numpy_raw_weights_are_accepted(cornell16):
    class NumpyBalance(Balance):
        def raw_weights(self, path):
            return np.asarray(path.rel_pdf)

    assert_close(grdf.render(cornell16, spp=2, scheme=NumpyBalance()),
                 grdf.render(cornell16, spp=2, scheme="balance"))


@pytest.mark.parametrize(
    "strategies,exc,match",
    [
        ("some", ValueError, "expected \"all\""),
        (["next_event", "teleport"], ValueError, 'unknown strategy kind "teleport"'),
        ([], ValueError, "is empty"),
        (3, TypeError, "strategies"),
    ],
)
def test_bad_declarations(cornell16, strategies, exc, match):
    class S(Balance):
        pass

    S.strategies = strategies
    with pytest.raises(exc, match=match):
        grdf.render(cornell16, spp=1, scheme=S())


def test_audit_passes_for_balance_in_python(tmp_path):
    for name in ("cornell-box.json", "test-b.json"):
        scene = small_scene(tmp_path, name, 32, 32)
        for recorded in (False, True):
            r = grdf.audit(scene, Balance(), paths=1500, seed=3, recorded=recorded)
            assert r["passed"], r["error"]
            assert r["paths"] == 1500 and r["worst"] < 1e-5 and r["error"] is None
    assert grdf.audit(scene, "specularity", paths=500)["passed"]


def test_audit_fails_for_a_scheme_that_drops_paths(cornell16):
    class DropsLongPaths(Balance):
        """Balance on paths of up to 4 vertices, no weight at all on longer ones: their
        contribution is lost (biased); the audit finds weights summing to 0."""

        def raw_weights(self, path):
            return path.rel_pdf if path.n <= 4 else [0.0] * (path.n + 1)

    r = grdf.audit(cornell16, DropsLongPaths(), paths=2000)
    assert not r["passed"] and "weights sum to 0" in r["error"], r
    assert "python:DropsLongPaths" in r["error"]


def test_audit_fails_for_negative_weights(cornell16):
    class Negative(Balance):
        def raw_weights(self, path):
            raw = list(path.rel_pdf)
            raw[path.s] = -raw[path.s]
            return raw

    r = grdf.audit(cornell16, Negative(), paths=500)
    assert not r["passed"] and "weight" in r["error"]


def test_audit_raises_the_schemes_exception(cornell16):
    class Boom(Balance):
        def raw_weights(self, path):
            raise RuntimeError("no weights today")

    with pytest.raises(RuntimeError, match="no weights today"):
        grdf.audit(cornell16, Boom(), paths=10)


@pytest.mark.parametrize("scheme", ["balance", Balance()])
def test_ctrl_c_interrupts_the_render(tmp_path, scheme):
    scene = small_scene(tmp_path, "cornell-box.json", 32, 32)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    t = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            # A budget of 20 CPU seconds: should the interrupt be missed, the test fails
            # (does not raise) instead of hanging.
            grdf.render(scene, seconds=20, scheme=scheme)
    finally:
        timer.cancel()
    assert time.perf_counter() - t < 10
    # The module still works afterwards.
    assert grdf.render(scene, spp=1).shape == (32, 32, 3)
