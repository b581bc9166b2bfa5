#!/usr/bin/env bash
# CI of the Python package, from a checkout: a fresh virtual environment, `pip install` of
# crates/python (maturin builds the extension with cargo), pytest and pandas, the grdf binary
# the tests compare with, then the tests and the example. Run after the cargo tests
# (.ci/run); about 4 minutes on 2 cores from a clean target/, most of it the release build.
# PYTHON picks the interpreter (default python3); GRDF_VENV the environment's folder.
set -euo pipefail
cd "$(dirname "$0")"
ROOT=$(cd ../.. && pwd)
PYTHON=${PYTHON:-python3}
VENV=${GRDF_VENV:-$ROOT/target/python-ci-venv}
rm -rf "$VENV"
"$PYTHON" -m venv "$VENV"
# Without a terminal pip prints no progress bars.
nice -n 19 "$VENV/bin/python" -m pip install --quiet . pytest==9.2.0 pandas==3.1.2
nice -n 19 cargo build --release --quiet -p runner --bin grdf
TARGET=${CARGO_TARGET_DIR:-$ROOT/target}
case "$TARGET" in /*) ;; *) TARGET=$ROOT/$TARGET ;; esac
export GRDF_CLI=$TARGET/release/grdf
# From another folder, so that `import grdf` is the installed package, not python/grdf.
cd tests
"$VENV/bin/python" -m pytest -q -p no:cacheprovider .
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
"$VENV/bin/python" ../examples/compare_schemes.py --out "$OUT" --quick
