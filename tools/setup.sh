#!/usr/bin/env bash
# Installs everything the workspace needs on a fresh Debian 12 machine (idempotent, quiet when done).
# System packages: lavapipe (mesa-vulkan-drivers), the Vulkan loader and headers, the Khronos validation
# layer, glslang/SPIRV-Tools (spirv-val for the shader tests), cmake/ninja/python3 for shaderc's
# build-from-source, and g++ (shaderc, and nv-flip's bundled C++ FLIP for skin-compare). Rust comes from rustup when cargo is missing. Then glslang/shaderc is built from
# source once per machine into ~/.cache/skin-shaderc (tools/shaderc-lib), which every checkout links.
# `skin view` and its test (crates/skin-cli/tests/cli_view.rs): Xvfb, a virtual X server, and the X11
# libraries winit loads at run time (libX11, libX11-xcb, libXcursor, libXi, libxkbcommon-x11).
set -euo pipefail
pkgs=(mesa-vulkan-drivers libvulkan1 libvulkan-dev vulkan-validationlayers vulkan-tools
      cmake ninja-build python3 g++ glslang-tools spirv-tools pkg-config git ca-certificates curl
      xvfb libx11-6 libx11-xcb1 libxcursor1 libxi6 libxkbcommon-x11-0)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if ! command -v cargo >/dev/null 2>&1; then
  if [ -x "$HOME/.cargo/bin/cargo" ]; then :; else
    echo "setup: installing Rust with rustup" >&2
    curl -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal >/dev/null
  fi
fi

# glslang/shaderc, once per machine and shaderc-sys version (about 10 minutes on 2 cores). A lock keeps
# two checkouts' setups from building it at the same time; the library appears in place atomically.
. "$(dirname "$0")/env.sh"
here="$(cd "$(dirname "$0")" && pwd)"
if ! grep -q "\"=$SKIN_SHADERC_VERSION\"" "$here/shaderc-lib/Cargo.toml"; then
  echo "setup: Cargo.lock has shaderc-sys $SKIN_SHADERC_VERSION but tools/shaderc-lib/Cargo.toml pins another version" >&2
  exit 1
fi
if [ ! -f "$SHADERC_LIB_DIR/libshaderc_combined.a" ]; then
  mkdir -p "$SKIN_SHADERC_CACHE"
  exec 9>"$SKIN_SHADERC_CACHE/.lock"
  flock 9
  if [ ! -f "$SHADERC_LIB_DIR/libshaderc_combined.a" ]; then
    echo "setup: building glslang/shaderc $SKIN_SHADERC_VERSION from source into $SKIN_SHADERC_CACHE (once per machine, about 10 minutes on 2 cores)" >&2
    build="$SKIN_SHADERC_CACHE/build"
    (unset SHADERC_LIB_DIR; cargo build -q --release --manifest-path "$here/shaderc-lib/Cargo.toml" --target-dir "$build")
    lib="$(find "$build/release/build" -name libshaderc_combined.a -path '*/out/*' | head -n 1)"
    if [ -z "$lib" ]; then
      echo "setup: the shaderc build finished but left no libshaderc_combined.a under $build" >&2
      exit 1
    fi
    rm -rf "$SHADERC_LIB_DIR.tmp"
    mkdir -p "$SHADERC_LIB_DIR.tmp"
    cp "$lib" "$SHADERC_LIB_DIR.tmp/"
    mv "$SHADERC_LIB_DIR.tmp" "$SHADERC_LIB_DIR"
    rm -rf "$build"
  fi
  exec 9>&-
fi
