#!/usr/bin/env bash
# Runs the whole test suite (installing what it needs first). Vulkan tests run on lavapipe with the
# Khronos validation layer and synchronization validation; any message fails them.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
"$here/setup.sh"
. "$here/env.sh"
cd "$here/.."
cargo test --workspace --no-fail-fast "$@"
