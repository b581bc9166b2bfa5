"""grdf from Python: render scenes, run sweeps, read results and compute the runner's error
metrics, and prototype weight schemes in Python.

Every function calls the same library code as the ``grdf`` command line (the crates
``runner`` and ``transport``), so ``grdf.render`` returns exactly the pixels of
``grdf render --out img.exr`` for the same arguments. Bad input raises an exception whose
message is the library's and names the file and the field: ``FileNotFoundError`` when the
named file does not exist, ``grdf.GrdfError`` (a ``ValueError``) for malformed or inconsistent
input, ``ValueError``/``TypeError`` for bad arguments. See ``crates/python/README.md``.
"""

import math
import operator
import os
import warnings

from . import _grdf
from ._grdf import REL_MSE_EPSILON, STRATEGY_KINDS, GrdfError, Path, __version__
from . import metrics

__all__ = [
    "GrdfError",
    "Path",
    "REL_MSE_EPSILON",
    "STRATEGY_KINDS",
    "audit",
    "load_results",
    "load_scene",
    "metrics",
    "read_exr",
    "render",
    "schemes",
    "sweep",
    "write_exr",
]


def _path(name, value):
    try:
        return os.fsdecode(os.fspath(value))
    except TypeError:
        raise TypeError(
            f"{name}: expected a path (str or os.PathLike), got {type(value).__name__}"
        ) from None


def _whole(name, value, lo, hi=2**64 - 1):
    """An integer in [lo, hi]; bools, fractions, NaN and non-numbers are refused."""
    if isinstance(value, bool):
        raise TypeError(f"{name}={value!r}: expected a whole number")
    try:
        n = operator.index(value)
    except TypeError:
        if isinstance(value, float):
            if not math.isfinite(value) or value != int(value):
                raise ValueError(f"{name}={value!r}: expected a whole number") from None
            n = int(value)
        else:
            raise TypeError(
                f"{name}={value!r}: expected a whole number, got {type(value).__name__}"
            ) from None
    if not lo <= n <= hi:
        raise ValueError(f"{name}={n}: must be in [{lo}, {hi}]")
    return n


def _number(name, value):
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(
        value, "__float__"
    ):
        raise TypeError(f"{name}={value!r}: expected a number")
    return float(value)


def render(
    scene,
    spp=None,
    scheme="path-tracing",
    seed=0,
    threads=0,
    max_depth=-1,
    sampler="sobol",
    pilot=None,
    info=False,
    strategies=False,
    *,
    rays=None,
    seconds=None,
    roulette=True,
    roulette_depth=None,
    strategy_depth=4,
    progress=False,
):
    """Render ``scene`` (a scene file path) and return a float32 array (height, width, 3) of
    linear RGB, row 0 at the top: the pixels ``grdf render SCENE --spp N ...`` writes to its
    full-float EXR.

    Budget: ``spp`` samples per pixel (16 when no budget is given), or ``rays`` (passes until at
    least that many rays are traced, the sweeps' equal-ray budget), or ``seconds`` (CPU
    seconds). ``scheme``: a name with parameters (``"balance"``, ``"power:beta=3"``; see
    ``schemes()``) or a Python weight scheme (an object with ``raw_weights(path)``, see the
    README). ``seed``, ``threads`` (0: one per core, or one for a Python scheme, which only
    gets slower with more; the image does not depend on it),
    ``max_depth`` (segments from the camera, -1 unlimited), ``sampler`` (``"sobol"`` or
    ``"independent"``), ``roulette`` (False needs ``max_depth``), ``roulette_depth``
    (segments before Russian roulette applies, 1 when None), ``pilot`` (a learning scheme's
    pilot share) are the CLI's options.

    ``info=True`` adds the JSON sidecar (a dict: scheme, spp, rays by kind, seconds, lost
    estimates, ...). ``strategies=True`` adds two dicts ``{(s, t): array}``, the weighted and
    the unweighted image of every strategy with at most ``strategy_depth`` segments (the
    CLI's ``--strategies``). The result is then a tuple ``(image, info, weighted,
    unweighted)`` without the parts not asked for.

    The GIL is released while rendering; Ctrl-C stops at the end of the current pass and
    raises ``KeyboardInterrupt``. An exception raised by a Python scheme stops the render and
    is raised here.
    """
    if sum(b is not None for b in (spp, rays, seconds)) > 1:
        raise ValueError("give one budget: spp, rays or seconds")
    spp = None if spp is None else _whole("spp", spp, 0, 2**32 - 1)
    if spp == 0:
        raise ValueError("spp=0: at least one sample per pixel is needed")
    rays = None if rays is None else _whole("rays", rays, 1)
    seconds = _number("seconds", seconds)
    if seconds is not None and not (math.isfinite(seconds) and seconds > 0):
        raise ValueError(f"seconds={seconds}: must be a positive number of CPU seconds")
    if not isinstance(sampler, str):
        raise TypeError(f"sampler={sampler!r}: expected \"sobol\" or \"independent\"")
    return _grdf.render(
        _path("scene", scene),
        spp,
        rays,
        seconds,
        scheme,
        _whole("seed", seed, 0),
        _whole("threads", threads, 0, 4096),
        _whole("max_depth", max_depth, -(2**31), 2**31 - 1),
        sampler,
        bool(roulette),
        None if roulette_depth is None else _whole("roulette_depth", roulette_depth, 0, 2**32 - 1),
        _number("pilot", pilot),
        bool(info),
        bool(strategies),
        _whole("strategy_depth", strategy_depth, 0, 2**32 - 1),
        bool(progress),
    )


def schemes():
    """The built-in weight schemes: a list of dicts with ``name``, ``description``,
    ``parameters`` (name → default value), ``default`` (the canonical name with the defaults),
    ``strategies`` (the kinds it evaluates), ``needs_pdfs``, ``learning`` and ``unbiased``."""
    return _grdf.schemes()


def load_scene(path):
    """Load and validate a scene file; return its summary (path, hash, width, height, files,
    shapes (primitives), materials, emitters, sensors, ...). Errors name the file and field."""
    return _grdf.load_scene(_path("path", path))


def audit(scene, scheme="balance", paths=5000, seed=1, recorded=False):
    """The weight audit (``transport::audit``) of a scheme (a name or a Python scheme) on
    ``paths`` random full paths of ``scene``: on every path the scheme's normalised weights over
    all its splits (s, t) must sum to one within 1e-5, be finite and non-negative, and vanish
    on strategies that cannot sample the path. ``recorded=True`` audits on the renderer's own
    recorded densities instead of independently recomputed ones.

    Returns a dict: ``passed``, ``paths``, ``worst`` (the largest |sum - 1|, None on failure),
    ``error`` (the first failure, naming the path and strategy, or None), ``scheme``, ``scene``,
    ``seed``. An exception raised by a Python scheme is raised here.
    """
    return _grdf.audit(
        _path("scene", scene),
        scheme,
        _whole("paths", paths, 1),
        _whole("seed", seed, 0),
        bool(recorded),
    )


def read_exr(path):
    """Read an OpenEXR image (as the runner reads renders and references) into a float32
    array (height, width, 3)."""
    return _grdf.read_exr(_path("path", path))


def write_exr(path, image, half=False):
    """Write an array (height, width, 3) as OpenEXR (float32, or half floats), atomically."""
    return _grdf.write_exr(_path("path", path), metrics._image("image", image), bool(half))


def sweep(experiment, out=None, shard=None, threads=0, reference_dir=None, show=False):
    """Run (or resume) an experiment file as ``grdf sweep`` does: one JSON line per cell in
    ``out/results.jsonl`` (default ``results/NAME``, relative to the current directory, as the
    CLI) plus ``out/aggregate.jsonl``. ``shard``: ``"K/N"`` or ``(K, N)``. Returns a dict:
    ``results``, ``aggregate`` (paths), ``cells``, ``skipped``, ``ran``, ``interrupted``,
    ``wall_seconds``. Ctrl-C stops it after the current pass, keeping every finished cell, and
    raises ``KeyboardInterrupt``; calling it again resumes."""
    return _grdf.sweep(
        _path("experiment", experiment),
        None if out is None else _path("out", out),
        shard,
        _whole("threads", threads, 0, 4096),
        None if reference_dir is None else _path("reference_dir", reference_dir),
        bool(show),
    )


def load_results(path, dataframe=None):
    """The records of a results file (``results.jsonl`` of a sweep or merge): a
    ``pandas.DataFrame`` if pandas is importable, else a list of dicts (one per cell; the
    fields are documented in experiments/README.md). ``dataframe=False`` always gives the list,
    ``dataframe=True`` requires pandas. An incomplete last line (left by a killed sweep) is
    ignored with a warning."""
    records, truncated = _grdf.read_results(_path("path", path))
    if truncated:
        warnings.warn(
            f"{os.fspath(path)}: ignored an incomplete last line of {truncated} bytes",
            stacklevel=2,
        )
    if dataframe is False:
        return records
    try:
        import pandas
    except ImportError:
        if dataframe:
            raise
        return records
    return pandas.DataFrame.from_records(records)
