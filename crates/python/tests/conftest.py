"""Shared fixtures: the repository's scenes, small copies of them in a test's tmp_path, and the
grdf command-line binary (to compare with; built with cargo unless GRDF_CLI names one)."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
SCENES = ROOT / "scenes"


def small_scene(tmp_path, name, width, height, edit=None):
    """A copy of scenes/NAME in tmp_path rendered at width x height (OBJ files by absolute
    path, so the copy loads from anywhere); `edit(dict)` may change it further."""
    spec = json.loads((SCENES / name).read_text())
    spec["camera"]["width"] = width
    spec["camera"]["height"] = height
    for shape in spec["shapes"]:
        if shape.get("type") == "obj":
            shape["file"] = str(SCENES / shape["file"])
    if edit is not None:
        edit(spec)
    out = tmp_path / f"{Path(name).stem}-{width}x{height}.json"
    out.write_text(json.dumps(spec))
    return out


@pytest.fixture
def cornell16(tmp_path):
    return small_scene(tmp_path, "cornell-box.json", 16, 12)


@pytest.fixture
def testb16(tmp_path):
    return small_scene(tmp_path, "test-b.json", 16, 16)


@pytest.fixture(scope="session")
def grdf_cli():
    """Path of the grdf binary of this checkout."""
    exe = os.environ.get("GRDF_CLI")
    if exe:
        return exe
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("cargo is not on PATH: set GRDF_CLI to the grdf binary of this checkout")
    subprocess.run(
        [cargo, "build", "--release", "--quiet", "-p", "runner", "--bin", "grdf"],
        cwd=ROOT,
        check=True,
    )
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    if not target.is_absolute():
        target = ROOT / target
    return str(target / "release" / "grdf")


def run_cli(exe, *args, cwd=None):
    r = subprocess.run([exe, *map(str, args)], cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"grdf {' '.join(map(str, args))} failed:\n{r.stderr}")
    return r
