#!/usr/bin/env bash
# Runs the test suite N times in a row and stops at the first failure, to catch tests that
# fail only sometimes (shared state, races, timing).
#
#   scripts/repeat-tests.sh N [CARGO TEST ARGS...]
#
# Without further arguments it runs the README's test command, `cargo test --workspace`;
# e.g. `scripts/repeat-tests.sh 20 -p runner --test cli_bad_input` repeats one test binary.
# The build is done once, before the first run. Each run's output is kept in
# target/repeat-tests/run-K.log; the exit status is that of the first failing run (0 if all pass).
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -lt 1 || ! "$1" =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: scripts/repeat-tests.sh N [CARGO TEST ARGS...]   (N ≥ 1 runs)" >&2
  exit 2
fi
n=$1
shift
args=("$@")
[[ ${#args[@]} -eq 0 ]] && args=(--workspace)
logs=target/repeat-tests
mkdir -p "$logs"
cargo test "${args[@]}" --no-run >"$logs/build.log" 2>&1 || {
  cat "$logs/build.log" >&2
  echo "build failed" >&2
  exit 1
}
for k in $(seq 1 "$n"); do
  start=$(date +%s)
  if cargo test "${args[@]}" >"$logs/run-$k.log" 2>&1; then
    echo "run $k/$n passed ($(($(date +%s) - start)) s)"
  else
    status=$?
    grep -E "^(---- |test .* FAILED|failures:)|panicked" "$logs/run-$k.log" >&2 || true
    echo "run $k/$n FAILED (exit $status); full output in $logs/run-$k.log" >&2
    echo "$((k - 1)) of $n runs passed before the failure" >&2
    exit "$status"
  fi
done
echo "all $n runs passed"
