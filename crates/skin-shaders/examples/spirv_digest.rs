//! Prints one line per embedded shader module: its name and an FNV-1a digest of its SPIR-V words.
//! `tools/check-build-cache.sh` builds this in two checkouts to prove that each one embeds the
//! shaders of its own `shaders/` folder.

fn main() {
    for shader in skin_shaders::all() {
        let digest = shader.spirv.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, w| {
            (h ^ u64::from(*w)).wrapping_mul(0x0000_0100_0000_01b3)
        });
        println!("{} {digest:016x}", shader.name);
    }
}
