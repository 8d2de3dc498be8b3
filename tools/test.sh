#!/usr/bin/env bash
# Runs the whole test suite (installing what it needs first). Vulkan tests run on lavapipe with the
# Khronos validation layer and synchronization validation; any message fails them. A test that needs
# something absent prints "SKIPPED: <test>: <why>" and is counted here (none does today: the head scan
# is in assets/). The suite includes the bad-input corpus (15 to 55 s), a bounded fuzz run of
# 1,000,000 cases (79 s in .ci/run on 2 cores), a 300-frame `skin soak` under sync validation (35 s on a loaded
# machine: crates/skin-cli/tests/cli_soak.rs) and the device fault injection of
# tests/render_faults.rs (every allocation, creation and submission failed in turn: 2 to 3 min).
# The last line totals every cargo test binary and the build-cache check (tools/check-build-cache.sh):
# "tests: N passed, N failed, N skipped".
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
"$here/setup.sh"
. "$here/env.sh"
cd "$here/.."
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
status=0
# --show-output: passing tests' output is kept, so their SKIPPED lines reach the log and the count.
cargo test --workspace --no-fail-fast "$@" -- --show-output 2>&1 | tee "$log" || status=$?
sum() { grep -E '^test result:' "$log" | grep -oE "[0-9]+ $1" | awk '{s += $1} END {print s + 0}'; }
passed=$(sum passed)
failed=$(sum failed)
skipped=$(grep -cE '^SKIPPED: ' "$log" || true)
# One more test outside cargo (whole-suite runs only, not `tools/test.sh -p CRATE`): two checkouts,
# one with an edited shader, each embeds its own SPIR-V.
if [ $# -eq 0 ]; then
  if "$here/check-build-cache.sh"; then passed=$((passed + 1)); else failed=$((failed + 1)); status=1; fi
fi
# The failing tests' own output again, last: CI keeps only the log's tail, and cargo prints it
# in the middle, among the passing binaries' output.
if [ "$failed" -gt 0 ]; then
  echo
  echo "the failing tests' output (cargo's failures: sections, again):"
  awk '/^failures:$/ { keep = 1 } /^test result:/ { keep = 0 } keep' "$log"
fi
echo
echo "tests: $passed passed, $failed failed, $skipped skipped"
exit "$status"
