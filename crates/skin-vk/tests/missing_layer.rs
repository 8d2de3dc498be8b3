//! With the validation layer not findable, `Validation::Sync` must fail loudly, naming it.
//! (Own test binary: it changes the process environment before any Vulkan call.)

use skin_vk::*;

#[test]
fn sync_validation_without_the_layer_is_an_error_naming_it() {
    skin_vk::testing::ensure_xdg_runtime_dir();
    let empty = std::env::temp_dir().join(format!("skin-vk-no-layers-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    // VK_LAYER_PATH replaces the loader's layer search path; VK_INSTANCE_LAYERS would force one in.
    std::env::set_var("VK_LAYER_PATH", &empty);
    std::env::remove_var("VK_ADD_LAYER_PATH");
    std::env::remove_var("VK_INSTANCE_LAYERS");
    std::env::remove_var("VK_LOADER_LAYERS_ENABLE");
    let err = Context::new(&ContextDesc {
        app_name: "no-layer".into(),
        validation: Validation::Sync,
        device: DeviceSelector::Default,
    })
    .err()
    .expect("context creation must fail without the layer");
    assert!(matches!(err, VkError::LayerMissing { .. }), "{err}");
    assert!(
        err.to_string().contains("VK_LAYER_KHRONOS_validation"),
        "{err}"
    );
    // Without validation the same environment works.
    let ctx = Context::new(&ContextDesc {
        app_name: "no-layer-off".into(),
        validation: Validation::Off,
        device: DeviceSelector::Default,
    })
    .unwrap();
    ctx.finish().unwrap();
}
