#!/bin/sh
# prelink.sh IN.a OUT.a: the static library as one relocatable object whose only global symbols
# are the C ABI's skin_* functions, archived as OUT.a.
#
# libskin_capi.a is an archive of Rust's objects and of glslang's (shaderc): linked into an engine
# that has its own glslang (or its own Rust staticlib), their global symbols clash or, worse, one
# copy silently serves both. An archive cannot hide its members' globals, so:
#   1. `ld -r --whole-archive` links every member into one relocatable object; references between
#      members are still symbolic, to symbols now defined inside that object;
#   2. `objcopy --keep-global-symbols` makes every other defined symbol local, so those references
#      bind inside the object and an engine's definitions of the same names are separate;
#      undefined references (libc, libstdc++, libvulkan) stay global, for the final link.
# objcopy cannot localise STB_GNU_UNIQUE symbols (`nm` type u): C++17 inline variables and the
# function-local statics of inline functions with their guard variables (about 35, from
# SPIRV-Tools, and libstdc++'s std::piecewise_construct). They stay global; linkers keep one copy
# per name, so they merge rather than clash (an engine whose own SPIRV-Tools has a different
# definition under the same name would get one of the two).
set -eu
if [ $# -ne 2 ]; then
    echo "usage: $0 libskin_capi.a out.a" >&2
    exit 2
fi
in=$1
out=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Rust's objects carry their LLVM bitcode (.llvmbc, .llvmcmd) for LTO; ld hands such objects to
# any LLVM plugin in /usr/lib/bfd-plugins, which fails on a newer LLVM's bitcode. Not needed here.
cp "$in" "$tmp/in.a"
objcopy --remove-section=.llvmbc --remove-section=.llvmcmd "$tmp/in.a"
ld -r --whole-archive "$tmp/in.a" -o "$tmp/skin_capi.o"
nm -g --defined-only "$tmp/skin_capi.o" | awk '$3 ~ /^skin_/ { print $3 }' >"$tmp/keep"
if [ ! -s "$tmp/keep" ]; then
    echo "$0: $in defines no skin_* symbol" >&2
    exit 1
fi
objcopy --keep-global-symbols="$tmp/keep" "$tmp/skin_capi.o"
rm -f "$out"
ar rcs "$out" "$tmp/skin_capi.o"
