#!/usr/bin/env bash
# The one command that runs every check: formatting, lints with warnings denied, and all tests
# (release mode: the physics tests run coarse models and need optimised code).
# Usage: ./test.sh            (from a fresh clone; installs nothing system-wide)
set -euo pipefail
cd "$(dirname "$0")"
export CARGO_TERM_COLOR=${CARGO_TERM_COLOR:-never}
# The bridge tests build `otm` with every output (zenoh, mcap, rerun, vtk: the default build; a
# cold 2-core build of Rerun takes about 11 min, of Zenoh 3.5). OTM_BRIDGE_FEATURES=mcap,vtk (say)
# builds fewer, and then the tests of the outputs left out FAIL: none passes without running.
export OTM_BRIDGE_FEATURES=${OTM_BRIDGE_FEATURES:-full}
echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy (warnings denied)"
cargo clippy --workspace --all-targets --release -- -D warnings
# The code behind features that the workspace build leaves off: the FMU and the C library with the
# bridge, and the lean `otm`.
cargo clippy -p otm-fmu -p otm-ffi --features otm-fmu/bridge,otm-ffi/bridge --all-targets --release -- -D warnings
cargo clippy -p otm-bridge --no-default-features --all-targets --release -- -D warnings
# otm-core without its contact feature: it builds, refuses a wall by name and runs a single body.
cargo clippy -p otm-core --no-default-features --all-targets --release -- -D warnings
echo "== cargo test (release)"
mkdir -p target
set +e
cargo test --workspace --release --no-fail-fast -- --nocapture > target/test-output.txt 2>&1
rc=$?
cargo test -p otm-core --no-default-features --release --test scene_errors -- --nocapture >> target/test-output.txt 2>&1
rc2=$?
[ $rc -eq 0 ] && rc=$rc2
set -e
grep -E "^(test |     Running|test result)|^(fbar|Tri|Quad|cook|footing|rubber|[a-z_]+:) " target/test-output.txt || true
if [ $rc -ne 0 ]; then
  tail -50 target/test-output.txt
  echo "TESTS FAILED (exit $rc; full output in target/test-output.txt)"
  exit $rc
fi
grep "test result" target/test-output.txt | awk '{p+=$4; f+=$6} END {print "== all tests: " p " passed, " f " failed"}'
