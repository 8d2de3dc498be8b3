//! Every embedded module is valid SPIR-V for Vulkan 1.3 (checked by SPIRV-Tools' `spirv-val`), and each
//! program's reflected descriptor interface and push-constant size equal what the Rust side declares.

use rspirv_reflect::{DescriptorType, Reflection};
use skin_shaders::interface::{DescriptorKind, PROGRAMS};
use std::collections::BTreeMap;
use std::io::Write;
use std::process::{Command, Stdio};

#[test]
fn every_module_passes_spirv_val() {
    let mut count = 0;
    for shader in skin_shaders::all() {
        let bytes: Vec<u8> = shader.spirv.iter().flat_map(|w| w.to_le_bytes()).collect();
        let mut child = Command::new("spirv-val")
            .args(["--target-env", "vulkan1.3", "-"])
            .stdin(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spirv-val (Debian package spirv-tools) must be installed: run tools/setup.sh");
        child.stdin.take().unwrap().write_all(&bytes).unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}: spirv-val: {}",
            shader.name,
            String::from_utf8_lossy(&out.stderr)
        );
        count += 1;
    }
    assert!(
        count >= 12,
        "expected every shader in shaders/ to be embedded, found {count}"
    );
}

fn kind_of(ty: DescriptorType) -> DescriptorKind {
    match ty {
        DescriptorType::COMBINED_IMAGE_SAMPLER => DescriptorKind::SampledImage,
        DescriptorType::STORAGE_IMAGE => DescriptorKind::StorageImage,
        DescriptorType::UNIFORM_BUFFER => DescriptorKind::UniformBuffer,
        DescriptorType::STORAGE_BUFFER => DescriptorKind::StorageBuffer,
        other => panic!("descriptor type {other:?} is not used by this project"),
    }
}

#[test]
fn declared_interfaces_match_reflection() {
    let mut programs_in_use = std::collections::BTreeSet::new();
    for program in PROGRAMS {
        let mut reflected: BTreeMap<u32, (DescriptorKind, u32)> = BTreeMap::new();
        let mut push_bytes = 0;
        for module in program.modules {
            programs_in_use.insert(*module);
            let shader = skin_shaders::shader(module).unwrap();
            let bytes: Vec<u8> = shader.spirv.iter().flat_map(|w| w.to_le_bytes()).collect();
            let reflection = Reflection::new_from_spirv(&bytes).unwrap();
            for (set, bindings) in reflection.get_descriptor_sets().unwrap() {
                assert_eq!(
                    set, 0,
                    "{}: {module} uses set {set}; the project pushes set 0 only",
                    program.name
                );
                for (binding, info) in bindings {
                    let count = match info.binding_count {
                        rspirv_reflect::BindingCount::One => 1,
                        rspirv_reflect::BindingCount::StaticSized(n) => n as u32,
                        rspirv_reflect::BindingCount::Unbounded => {
                            panic!("{module}: unbounded array")
                        }
                    };
                    let entry = (kind_of(info.ty), count);
                    let previous = reflected.insert(binding, entry);
                    assert!(
                        previous.is_none() || previous == Some(entry),
                        "{module}: binding {binding} disagrees between stages"
                    );
                }
            }
            if let Some(range) = reflection.get_push_constant_range().unwrap() {
                push_bytes = push_bytes.max(range.offset + range.size);
            }
        }
        let declared: BTreeMap<u32, (DescriptorKind, u32)> = program
            .bindings
            .iter()
            .map(|b| (b.binding, (b.kind, b.count)))
            .collect();
        assert_eq!(
            declared, reflected,
            "program {}: declared bindings differ from the SPIR-V",
            program.name
        );
        assert_eq!(
            program.push_constant_bytes, push_bytes,
            "program {}: push-constant bytes",
            program.name
        );
    }
    for shader in skin_shaders::all() {
        assert!(
            programs_in_use.contains(shader.name),
            "{} is in shaders/ but in no Program",
            shader.name
        );
    }
}

#[test]
fn runtime_recompilation_matches_the_embedded_module() {
    let embedded = skin_shaders::shader("blur.comp").unwrap();
    let fresh = skin_shaders::compile_from_disk(skin_shaders::source_dir(), "blur.comp").unwrap();
    assert_eq!(embedded.spirv, &fresh[..]);
}

#[test]
fn compile_errors_name_file_and_line() {
    let dir = std::env::temp_dir().join(format!("skin-shader-err-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("bad.comp"),
        "#version 460\nlayout(local_size_x = 1) in;\nvoid main() {\n  undeclared = 1;\n}\n",
    )
    .unwrap();
    let err = skin_shaders::compile_from_disk(&dir, "bad.comp")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("bad.comp:4"),
        "error should name bad.comp line 4: {err}"
    );
    let err = skin_shaders::shader("nope.comp").unwrap_err().to_string();
    assert!(
        err.contains("nope.comp") && err.contains("blur.comp"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
