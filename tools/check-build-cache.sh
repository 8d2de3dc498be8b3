#!/usr/bin/env bash
# Two checkouts of this repository, one with an edited shader, each built with its own target folder
# and the machine's one shared shaderc library (tools/env.sh). Passes when each checkout embeds the
# SPIR-V of its own shaders/ folder, before and after the edit is undone: the trap of a target folder
# shared between checkouts (a clone's shader edits taken as up to date) cannot come back unnoticed.
# Run by tools/test.sh; prints "build-cache check: ok" or says what differed and exits 1.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
"$here/setup.sh"
. "$here/env.sh"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
git clone -q "$here/.." "$tmp/a"
git clone -q "$here/.." "$tmp/b"

# Each checkout's own tools/env.sh decides its target folder, as it would for a user.
digest() (
  cd "$1"
  unset CARGO_TARGET_DIR
  . tools/env.sh
  cargo run -q -p skin-shaders --example spirv_digest
)
field() { awk -v n="$2" '$1 == n { print $2 }' <<<"$1"; }
fail() { echo "build-cache check: FAILED: $*" >&2; exit 1; }

a0="$(digest "$tmp/a")"
[ -n "$(field "$a0" copy.comp)" ] || fail "checkout a embeds no copy.comp"
[ "$(field "$a0" copy.comp)" != "$(field "$a0" dilate.comp)" ] || fail "copy.comp and dilate.comp compile alike"

# The edit: b's copy.comp becomes dilate.comp's source.
cp "$tmp/b/shaders/dilate.comp" "$tmp/b/shaders/copy.comp"
b0="$(digest "$tmp/b")"
[ "$(field "$b0" copy.comp)" != "$(field "$a0" copy.comp)" ] || fail "checkout b did not rebuild its edited copy.comp"
[ "$(grep -v '^copy.comp ' <<<"$b0")" = "$(grep -v '^copy.comp ' <<<"$a0")" ] || fail "checkout b's other shaders differ from a's"

a1="$(digest "$tmp/a")"
[ "$a1" = "$a0" ] || fail "checkout a changed after checkout b was built"

# Undo the edit in b: rebuilt from b's own files again.
git -C "$tmp/b" checkout -q -- shaders/copy.comp
b1="$(digest "$tmp/b")"
[ "$b1" = "$a0" ] || fail "checkout b did not rebuild after its edit was undone"
echo "build-cache check: ok (two checkouts, own target folders, one shaderc library at $SHADERC_LIB_DIR)"
