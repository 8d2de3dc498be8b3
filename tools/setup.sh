#!/usr/bin/env bash
# Installs everything the workspace needs on a fresh Debian 12 machine (idempotent, quiet when done).
# System packages: lavapipe (mesa-vulkan-drivers), the Vulkan loader and headers, the Khronos validation
# layer, glslang/SPIRV-Tools (spirv-val for the shader tests), and cmake/ninja/python3 for shaderc's
# build-from-source. Rust comes from rustup when cargo is missing.
set -euo pipefail
pkgs=(mesa-vulkan-drivers libvulkan1 libvulkan-dev vulkan-validationlayers vulkan-tools
      cmake ninja-build python3 glslang-tools spirv-tools pkg-config git ca-certificates curl)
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
