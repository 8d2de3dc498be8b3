# Sourced by the tool scripts after setup.sh.
# - CARGO_TARGET_DIR: this checkout's own target/ folder (override to taste). A target folder shared
#   between checkouts is a trap: cargo names a path package's artifacts independently of its folder,
#   so one checkout can reuse another's build-script outputs (and shaders embedded from its files).
# - SHADERC_LIB_DIR: glslang/shaderc built from source once per machine (tools/setup.sh) and linked by
#   every checkout, so its ~10 minute build is paid once, not once per checkout.
# - XDG_RUNTIME_DIR: a private folder for the Vulkan loader.
_skin_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PATH="$HOME/.cargo/bin:$PATH"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$_skin_root/target}"
SKIN_SHADERC_VERSION="$(awk '$0 == "name = \"shaderc-sys\"" { getline; gsub(/"/, "", $3); print $3 }' "$_skin_root/Cargo.lock")"
export SKIN_SHADERC_VERSION
# SKIN_SHADERC_HOME (default ~/.cache/skin-shaderc) holds one build per shaderc-sys version.
export SKIN_SHADERC_CACHE="${SKIN_SHADERC_HOME:-$HOME/.cache/skin-shaderc}/shaderc-sys-$SKIN_SHADERC_VERSION"
export SHADERC_LIB_DIR="$SKIN_SHADERC_CACHE/lib"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$HOME/.cache/skin-xdg}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
unset _skin_root
