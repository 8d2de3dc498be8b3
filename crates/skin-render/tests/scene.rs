//! Scene files: the embedded default, the head scan, and error messages that name file and key.

use glam::Vec3;
use skin_render::material::{AlbedoSource, ProfileSource};
use skin_render::mesh::Deformation;
use skin_render::scene::*;
use std::path::{Path, PathBuf};

const MINIMAL: &str = r#"
[camera]
position = [0.0, 0.0, 500.0]
target = [0.0, 0.0, 0.0]
[mesh]
primitive = "plane"
size = [200.0, 100.0]
uv_scale = [2.0, 1.0]
"#;

fn parse(extra: &str) -> Result<Scene, SceneError> {
    Scene::from_toml_str(&format!("{MINIMAL}\n{extra}"), Path::new("."), "scene.toml")
}

/// Replaces the `[mesh]` part of MINIMAL.
fn parse_mesh(mesh: &str) -> Result<Scene, SceneError> {
    let head = MINIMAL.split("[mesh]").next().unwrap();
    Scene::from_toml_str(
        &format!("{head}\n[mesh]\n{mesh}"),
        Path::new("."),
        "scene.toml",
    )
}

fn err(r: Result<Scene, SceneError>) -> String {
    r.expect_err("the scene should be rejected").to_string()
}

#[test]
fn default_scene_is_complete() {
    let s = Scene::default_scene();
    assert_eq!(s.lights.len(), 2);
    assert_eq!(s.mesh, MeshSource::Head);
    assert_eq!(s.material.profile, ProfileSource::DeonSkin);
    assert_eq!(s.material.albedo, AlbedoSource::ProceduralSkin);
    assert!(s.render.tsm && s.render.stretch && s.render.seams && s.render.specular);
    let mesh = s.mesh.build().unwrap();
    // The camera sees the head: every vertex of the right half projects inside the frame.
    let vp = s.camera.proj(10.0, 5000.0) * s.camera.view();
    for p in mesh.positions.iter().filter(|p| p[0] > 0.0) {
        let c = vp * glam::Vec4::new(p[0], p[1], p[2], 1.0);
        let ndc = c.truncate() / c.w;
        assert!(
            ndc.x.abs() < 1.0 && ndc.y.abs() < 1.0 && (0.0..1.0).contains(&ndc.z),
            "{p:?} -> {ndc}"
        );
    }
    let m = s.resolve_material().unwrap();
    assert_eq!(m.gaussians.len(), 6);

    // The back light reaches the inner face of the right ear flap unobstructed, and not its outer
    // face, so what the camera sees of that light on the flap can only come through it (TSM).
    let Light::Point { position, .. } = s.lights[1] else {
        panic!("light 2 is a point light")
    };
    let tilt = 30f32.to_radians();
    let thin = Vec3::new(tilt.cos(), 0.0, tilt.sin());
    let centre = Vec3::new(72.0, -5.0, -10.0) + Vec3::new(tilt.sin(), 0.0, -tilt.cos()) * 13.0;
    let inner = centre - thin * 1.5;
    let to_light = (Vec3::from(position) - inner).normalize();
    assert!(
        to_light.dot(-thin) > 0.2 && to_light.dot(thin) < -0.2,
        "{to_light}"
    );
    let hits = common::ray_hits(&mesh, inner + to_light * 0.01, to_light);
    assert!(
        hits.iter().all(|t| *t < 0.0),
        "the back light is blocked: hits at {hits:?}"
    );
    // The camera sees the flap's outer face.
    let to_camera = (Vec3::from(s.camera.position) - (centre + thin * 1.5)).normalize();
    assert!(to_camera.dot(thin) > 0.3);
}

#[test]
fn minimal_scene_defaults() {
    let s = parse("").unwrap();
    assert_eq!(s.camera.up, [0.0, 1.0, 0.0]);
    assert_eq!(s.render, RenderSettings::default());
    assert_eq!(
        s.mesh,
        MeshSource::Plane {
            size: [200.0, 100.0],
            uv_scale: [2.0, 1.0],
            segments: 32
        }
    );
    assert_eq!(s.material.mix, 0.5);
    assert_eq!(s.environment.source, EnvironmentSource::Constant([0.0; 3]));
    assert!(s.lights.is_empty() && s.animation.is_none());
}

#[test]
fn camera_projection_is_vulkan_style() {
    let s = parse("").unwrap();
    let vp = s.camera.proj(1.0, 1000.0) * s.camera.view();
    let at = |p: [f32; 3]| {
        let c = vp * glam::Vec4::new(p[0], p[1], p[2], 1.0);
        c.truncate() / c.w
    };
    let centre = at([0.0, 0.0, 0.0]);
    assert!(centre.x.abs() < 1e-6 && centre.y.abs() < 1e-6 && centre.z > 0.0 && centre.z < 1.0);
    // +y (up) lands in the upper half of the image: Vulkan's clip y points down.
    assert!(at([0.0, 10.0, 0.0]).y < 0.0);
    assert!(at([10.0, 0.0, 0.0]).x > 0.0);
    // Near plane at depth 0, far plane at depth 1.
    let (near, far) = (at([0.0, 0.0, 499.0]).z, at([0.0, 0.0, -500.0]).z);
    assert!(
        near.abs() < 1e-4 && (far - 1.0).abs() < 1e-4,
        "near {near}, far {far}"
    );
}

#[test]
fn lights_environment_animation() {
    let s = parse(
        r#"
[[light]]
kind = "point"
position = [0.0, 100.0, 400.0]
intensity = [1e5, 1e5, 1e5]
[[light]]
kind = "directional"
direction = [0.0, -1.0, -1.0]
irradiance = [1.0, 0.9, 0.8]
[environment]
constant = [0.1, 0.1, 0.1]
intensity = 2.0
[animation]
kind = "stretch"
amplitude = 0.5
frames = 60
"#,
    )
    .unwrap();
    assert!(matches!(
        s.lights[1],
        Light::Directional {
            irradiance: [1.0, 0.9, 0.8],
            ..
        }
    ));
    assert_eq!(s.environment.intensity, 2.0);
    let a = s.animation.as_ref().unwrap();
    assert_eq!(a.deformation, Deformation::Stretch { amplitude: 0.5 });
    assert!(a.t(0).abs() < 1e-6 && (a.t(30) - 1.0).abs() < 1e-6 && (a.t(15) - 0.5).abs() < 1e-6);
    let base = s.mesh.build().unwrap();
    let f30 = s.mesh_for_frame(&base, 30).unwrap();
    assert!((f30.bounds().size()[0] - 300.0).abs() < 1e-3);
    assert_eq!(
        s.mesh_for_frame(&base, 0).unwrap().positions,
        base.positions
    );
}

#[test]
fn errors_name_file_section_and_key() {
    assert_eq!(
        err(parse("[render]\nirradiance_size = 100000")),
        "scene.toml: [render] irradiance_size = 100000 is out of range 16..=8192"
    );
    assert_eq!(
        err(parse("[material]\nmix = 1.5")),
        "scene.toml: [material] mix = 1.5 is out of range 0..=1"
    );
    let e = err(parse("[material]\npreset = \"skin1\"\ngaussian_count = 9"));
    assert!(
        e.contains("[material] gaussian_count = 9 is out of range 2..=8"),
        "{e}"
    );
    let e = err(parse("[material]\ngaussian_count = 4"));
    assert!(
        e.contains("[material] gaussian_count only applies to fitted profiles"),
        "{e}"
    );
    let e = err(parse("[material]\ngaussians = [[0.1, 1.0, 1.0, 1.0]]"));
    assert!(
        e.contains("[material] gaussians (count) = 1 is out of range 2..=8"),
        "{e}"
    );
    let e = err(parse(
        "[material]\ngaussians = [[0.1, 1.0, 1.0, 1.0], [-2.0, 0.0, 0.0, 0.0]]",
    ));
    assert!(e.contains("gaussians[1]"), "{e}");
    let e = err(parse(
        "[material]\nsigma_a = [0.1, nan, 0.1]\nsigma_s_prime = [1.0, 1.0, 1.0]",
    ));
    assert!(
        e.contains("[material] sigma_a") && e.contains("finite"),
        "{e}"
    );
    let e = err(parse("[material]\npreset = \"jade\""));
    assert!(
        e.contains("preset = \"jade\" is not a known preset") && e.contains("skin1"),
        "{e}"
    );
    let e = err(parse(
        "[material]\npreset = \"skin1\"\nsigma_a = [0.1, 0.1, 0.1]",
    ));
    assert!(e.contains("only one"), "{e}");
    let e = err(parse(
        "[[light]]\nkind = \"point\"\nposition = [0.0, 0.0, 1.0]\nintensity = [1.0, -1.0, 1.0]",
    ));
    assert!(
        e.contains("[light] #1 intensity") && e.contains(">= 0"),
        "{e}"
    );
    let e = err(parse("[[light]]\nkind = \"point\"\nposition = [0.0, 0.0, 1.0]\nintensity = [1.0, 1.0, 1.0]\nradius = 3.0"));
    assert!(e.starts_with("scene.toml: ") && e.contains("radius"), "{e}");
    let e = err(parse(
        "[[light]]\nkind = \"spot\"\nposition = [0.0, 0.0, 1.0]",
    ));
    assert!(e.contains("spot"), "{e}");
    let e = err(parse("[render]\nirradiance_sise = 512"));
    assert!(
        e.starts_with("scene.toml: ") && e.contains("irradiance_sise"),
        "{e}"
    );
    let e = err(Scene::from_toml_str("[camera]\nposition = [nan, 0.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\n[mesh]\nprimitive = \"head\"", Path::new("."), "scene.toml"));
    assert!(
        e.contains("[camera] position") && e.contains("finite"),
        "{e}"
    );
    let e = err(parse("[camera]\nfov_y_deg = 0.0"));
    assert!(e.starts_with("scene.toml:"), "{e}"); // duplicate [camera] table: a parse error
    let e = err(parse_mesh("primitive = \"torus\""));
    assert!(e.contains("[mesh] primitive = \"torus\""), "{e}");
    let e = err(parse_mesh("primitive = \"sphere\"\nradius = -5.0"));
    assert!(e.contains("[mesh] radius"), "{e}");
    let e = err(parse_mesh("primitive = \"sphere\"\nthickness = 2.0"));
    assert!(
        e.contains("[mesh] thickness is not used by primitive = \"sphere\""),
        "{e}"
    );
    let e = err(parse_mesh("primitive = \"slab\"\nthickness = 0.0"));
    assert!(e.contains("[mesh] thickness"), "{e}");
    let e = err(parse("[animation]\nkind = \"twist\"\namplitude = 1.0"));
    assert!(e.contains("[animation] kind = \"twist\""), "{e}");
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skin-render-scene-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn relative_paths_and_missing_files() {
    let d = temp_dir("paths");
    std::fs::create_dir_all(d.join("meshes")).unwrap();
    std::fs::write(
        d.join("meshes/tri.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    let scene = |mesh: &str, material: &str| {
        format!("[camera]\nposition = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\n[mesh]\n{mesh}\n[material]\n{material}\n")
    };
    let file = d.join("scene.toml");
    std::fs::write(&file, scene("obj = \"meshes/tri.obj\"\nscale = 10.0", "")).unwrap();
    let s = Scene::load(&file).unwrap();
    assert_eq!(
        s.mesh,
        MeshSource::Obj {
            path: d.join("meshes/tri.obj"),
            scale: 10.0
        }
    );
    assert_eq!(s.mesh.build().unwrap().bounds().max, [10.0, 10.0, 0.0]);

    std::fs::write(&file, scene("obj = \"meshes/missing.obj\"", "")).unwrap();
    let e = err(Scene::load(&file));
    assert!(
        e.contains("scene.toml") && e.contains("[mesh] obj = \"meshes/missing.obj\""),
        "{e}"
    );
    std::fs::write(
        &file,
        scene("primitive = \"head\"", "albedo_map = \"skin.jpg\""),
    )
    .unwrap();
    let e = err(Scene::load(&file));
    assert!(
        e.contains("[material] albedo_map = \"skin.jpg\"") && e.contains("does not exist"),
        "{e}"
    );
    let e = err(Scene::load(d.join("absent.toml")));
    assert!(e.contains("absent.toml"), "{e}");
    std::fs::remove_dir_all(&d).ok();
}

mod common;

#[test]
fn head_scan_scene_frames_the_face() {
    let Some(shared) = common::shared_dir("head_scan_scene_frames_the_face") else {
        return;
    };
    let dir = shared.join("assets/lpshead");
    let s = Scene::head_scan(&dir).unwrap();
    assert!(matches!(s.material.albedo, AlbedoSource::Map(ref p) if p.ends_with("Map-COL.jpg")));
    assert!(s
        .material
        .normal_map
        .as_ref()
        .unwrap()
        .ends_with("Infinite-Level_02_Tangent_SmoothUV.jpg"));
    let mesh = s.mesh.build().unwrap();
    let vp = s.camera.proj(10.0, 5000.0) * s.camera.view();
    // The face (front of the head, above the chin at about y = -125 mm) is in the frame, and the
    // nose tip (the most +z vertex) is near the image centre.
    let mut inside = 0;
    let mut face = 0;
    for p in mesh
        .positions
        .iter()
        .filter(|p| p[1] > -125.0 && p[2] > 0.0)
    {
        face += 1;
        let c = vp * glam::Vec4::new(p[0], p[1], p[2], 1.0);
        let ndc = c.truncate() / c.w;
        inside += (ndc.x.abs() < 1.0 && ndc.y.abs() < 1.0) as usize;
    }
    assert_eq!(inside, face, "part of the face is outside the frame");
    let nose = mesh
        .positions
        .iter()
        .max_by(|a, b| a[2].total_cmp(&b[2]))
        .unwrap();
    let c = vp * glam::Vec4::new(nose[0], nose[1], nose[2], 1.0);
    assert!(
        (c.x / c.w).abs() < 0.4 && (c.y / c.w).abs() < 0.4,
        "nose at {:?}",
        c.truncate() / c.w
    );
    let e = err(Scene::head_scan("/nonexistent/lpshead"));
    assert!(
        e.contains("head.obj") && e.contains("does not exist"),
        "{e}"
    );
}
