#!/usr/bin/env bash
# The one command that runs every check: formatting, lints with warnings denied, and all tests
# (release mode: the physics tests run coarse models and need optimised code).
# Usage: ./test.sh            (from a fresh clone; installs only libclang-dev system-wide, for the
#                               bindgen of the fmi crate, when it is missing)
set -euo pipefail
cd "$(dirname "$0")"
# The fmi crate (tests/tests/fmu_rust_master.rs) runs bindgen at build time, which needs libclang.
# (Not `grep -q`: under pipefail its early exit SIGPIPEs ldconfig and reads as "missing". The
# pattern is libclang itself: libclang-cpp, which other packages bring, does not serve bindgen.)
if ! ldconfig -p 2>/dev/null | grep -E 'libclang(-[0-9.]+)?\.so' >/dev/null; then
  echo "== installing libclang-dev (bindgen of the fmi crate)"
  SUDO=""
  if [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1; then SUDO=sudo; fi
  $SUDO apt-get install -y --no-install-recommends libclang-dev \
    || { $SUDO apt-get update && $SUDO apt-get install -y --no-install-recommends libclang-dev; }
fi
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
  # The reason of each failing test first (the tail below may only show the last target's run).
  echo "== panics"
  grep -E -A12 "panicked at|^---- .* stdout ----" target/test-output.txt | head -200 || true
  echo "== tail"
  tail -50 target/test-output.txt
  echo "TESTS FAILED (exit $rc; full output in target/test-output.txt)"
  exit $rc
fi
grep "test result" target/test-output.txt | awk '{p+=$4; f+=$6} END {print "== all tests: " p " passed, " f " failed"}'
