# Sourced by the tool scripts: one cargo build cache outside the clone (so shaderc's ~10 minute
# build-from-source is paid once per machine), and a private XDG_RUNTIME_DIR for the Vulkan loader.
export PATH="$HOME/.cargo/bin:$PATH"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/skin-target}"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$HOME/.cache/skin-xdg}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
