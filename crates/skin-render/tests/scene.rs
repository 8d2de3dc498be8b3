//! Scene files: the embedded default, the head scan, and error messages that name file and key.

use glam::Vec3;
use skin_render::material::{AlbedoSource, MapSource, ProfileSource};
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

fn default() -> Scene {
    Scene::default_scene().expect("the default scene loads from assets/")
}

/// Unit vector from `p` to `q`.
fn toward(p: Vec3, q: Vec3) -> Vec3 {
    (q - p).normalize()
}

/// Whether the segment from `p` (nudged off the surface along `n`, to the side facing `q`) to
/// `q` crosses the mesh.
fn blocked(mesh: &skin_render::Mesh, p: Vec3, n: Vec3, q: Vec3) -> bool {
    let d = toward(p, q);
    let o = p + n * 0.05 * n.dot(d).signum();
    let len = (q - o).length();
    common::ray_hits(mesh, o, d)
        .iter()
        .any(|t| *t > 1e-4 && *t < len)
}

#[test]
fn default_scene_is_the_head_scan_lit_to_show_the_papers_effects() {
    let s = default();
    assert_eq!(s.label, DEFAULT_SCENE_LABEL);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let assets = default_scene_dir();
    for file in ["SOURCE.md", "LeePerrySmith_License.txt", "head.mtl"] {
        assert!(assets.join("lpshead").join(file).is_file(), "{file}");
    }
    assert_eq!(
        s.mesh,
        MeshSource::Obj {
            path: assets.join("lpshead/head.obj"),
            scale: 1000.0
        }
    );
    assert_eq!(
        s.material.albedo,
        AlbedoSource::Map(assets.join("lpshead/Map-COL.jpg"))
    );
    assert_eq!(
        s.material.normal_map,
        Some(MapSource::File(
            assets.join("lpshead/Infinite-Level_02_Tangent_SmoothUV.jpg")
        ))
    );
    assert_eq!(
        s.material.specular_map,
        Some(MapSource::File(assets.join("lpshead/Map-SPEC.jpg")))
    );
    assert_eq!(s.material.profile, ProfileSource::DeonSkin);
    assert_eq!(s.lights.len(), 2);
    assert!(s.render.tsm && s.render.stretch && s.render.seams && s.render.specular);
    assert_eq!(s.resolve_material().unwrap().gaussians.len(), 6);
    let mesh = s.mesh.build().unwrap();
    let warnings = s.geometry_warnings(&mesh);
    assert!(warnings.is_empty(), "{warnings:?}");

    // The face (front of the head above the chin at y = -125 mm) is in the frame and the nose tip
    // (the most +z vertex) near the image centre.
    let vp = s.camera.proj(10.0, 5000.0) * s.camera.view();
    let ndc = |p: Vec3| {
        let c = vp * p.extend(1.0);
        c.truncate() / c.w
    };
    let points: Vec<(Vec3, Vec3)> = (0..mesh.positions.len())
        .map(|i| (Vec3::from(mesh.positions[i]), Vec3::from(mesh.normals[i])))
        .collect();
    assert!(points
        .iter()
        .filter(|(p, _)| p.y > -125.0 && p.z > 0.0)
        .all(|(p, _)| ndc(*p).x.abs() < 1.0 && ndc(*p).y.abs() < 1.0));
    let nose = points
        .iter()
        .max_by(|a, b| a.0.z.total_cmp(&b.0.z))
        .unwrap()
        .0;
    assert!(
        ndc(nose).x.abs() < 0.4 && ndc(nose).y.abs() < 0.4,
        "nose at {}",
        ndc(nose)
    );

    let position = |l: &Light| match l {
        Light::Point { position, .. } => Vec3::from(*position),
        Light::Directional { .. } => panic!("the default lights are point lights"),
    };
    let (key, back) = (position(&s.lights[0]), position(&s.lights[1]));
    let cam = Vec3::from(s.camera.position);
    let seen = |p: Vec3, n: Vec3| n.dot(toward(p, cam)) > 0.1 && !blocked(&mesh, p, n, cam);

    // Soft terminator: of the face vertices the camera sees, the key light reaches a good part
    // and misses a good part, so its terminator (where the profile's blur shows) crosses the view.
    let (mut lit, mut dark) = (0, 0);
    for &(p, n) in points
        .iter()
        .filter(|(p, _)| p.y > -125.0 && p.z > -20.0)
        .step_by(3)
    {
        if seen(p, n) {
            if n.dot(toward(p, key)) > 0.0 && !blocked(&mesh, p, n, key) {
                lit += 1;
            } else {
                dark += 1;
            }
        }
    }
    let lit_fraction = lit as f64 / (lit + dark) as f64;

    // Light through the ear: vertices of the right ear (x < -62 mm) that the camera sees and that
    // face away from the back light, whose ray toward it leaves the skin within 6 mm and then
    // reaches the light unobstructed. What the camera sees of the back light there can only come
    // through the ear (the translucent shadow maps).
    let mut through_ear = 0;
    for &(p, n) in points
        .iter()
        .filter(|(p, _)| p.x < -62.0 && (-70.0..20.0).contains(&p.y))
    {
        let d = toward(p, back);
        if !seen(p, n) || n.dot(d) > -0.05 {
            continue;
        }
        let exits: Vec<f32> = common::ray_hits(&mesh, p - n * 0.05, d)
            .into_iter()
            .filter(|t| *t > 1e-4)
            .collect();
        if exits.len() == 1 && exits[0] < 6.0 {
            through_ear += 1;
        }
    }

    // Specular on the forehead: at the forehead's front-most vertex the key light's half vector
    // lies within 20 degrees of the normal, inside the Beckmann lobe (m = 0.3), and the key light
    // reaches it.
    let &(fp, fnrm) = points
        .iter()
        .filter(|(p, _)| p.x.abs() < 10.0 && (40.0..80.0).contains(&p.y))
        .max_by(|a, b| a.0.z.total_cmp(&b.0.z))
        .unwrap();
    let h = (toward(fp, key) + toward(fp, cam)).normalize();
    let half_angle = h.dot(fnrm).clamp(-1.0, 1.0).acos().to_degrees();
    eprintln!(
        "default scene: the key light reaches {lit} of {} face vertices the camera sees \
         ({:.0} %); {through_ear} right-ear vertices the camera sees get the back light through \
         <= 6 mm of ear; forehead vertex {fp}: half vector {half_angle:.1} deg from the normal",
        lit + dark,
        100.0 * lit_fraction
    );
    assert!(
        (0.3..0.85).contains(&lit_fraction),
        "lit fraction {lit_fraction:.2}: the terminator should cross the visible face"
    );
    assert!(through_ear >= 20, "{through_ear} ear vertices");
    assert!(half_angle < 20.0, "{half_angle:.1} deg");
    assert!(seen(fp, fnrm) && !blocked(&mesh, fp, fnrm, key));
}

#[test]
fn partial_scene_takes_missing_sections_from_the_default() {
    let d = default();
    // Only [camera] and [mesh]: lights, environment, material and render are the default's.
    let s = parse("").unwrap();
    assert_eq!(s.camera.position, [0.0, 0.0, 500.0]);
    assert_eq!(s.camera.up, [0.0, 1.0, 0.0]);
    assert_eq!(
        s.mesh,
        MeshSource::Plane {
            size: [200.0, 100.0],
            uv_scale: [2.0, 1.0],
            segments: 32
        }
    );
    assert_eq!(s.lights, d.lights);
    assert_eq!(s.environment, d.environment);
    assert_eq!(s.material, d.material);
    assert_eq!(s.render, d.render);
    assert!(s.animation.is_none());
    // The default's maps are laid out for the head's UVs: said, not refused.
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    assert!(
        s.warnings[0]
            .starts_with("scene.toml: [mesh] is this file's but [material] is the default scene's")
            && s.warnings[0].contains("albedo_map, normal_map, specular_map"),
        "{:?}",
        s.warnings
    );

    // Only [material]: the default head in this material. The section replaces the default's as a
    // whole: keys it leaves out take their per-key defaults, not the default scene's values.
    let s = Scene::from_toml_str(
        "[material]\nalbedo = [0.8, 0.6, 0.5]\n",
        Path::new("."),
        "m.toml",
    )
    .unwrap();
    assert_eq!(
        (&s.camera, &s.lights, &s.mesh),
        (&d.camera, &d.lights, &d.mesh)
    );
    assert_eq!(s.material.albedo, AlbedoSource::Constant([0.8, 0.6, 0.5]));
    assert_eq!(
        (s.material.normal_map.as_ref(), s.material.rho_s),
        (None, 0.18)
    );
    assert!(s.warnings.is_empty());

    // Only a light: it replaces both default lights.
    let s = Scene::from_toml_str(
        "[[light]]\nkind = \"directional\"\ndirection = [0.0, 0.0, -2.0]\nirradiance = [1.0, 1.0, 1.0]\n",
        Path::new("."),
        "l.toml",
    )
    .unwrap();
    assert_eq!(
        s.lights,
        vec![Light::Directional {
            direction: [0.0, 0.0, -1.0], // normalised on reading
            irradiance: [1.0, 1.0, 1.0]
        }]
    );
    assert_eq!(
        (&s.camera, &s.material, &s.render),
        (&d.camera, &d.material, &d.render)
    );

    // `light = []`: no lights at all.
    let s = Scene::from_toml_str(
        "light = []\n[render]\ntsm = false\n",
        Path::new("."),
        "n.toml",
    )
    .unwrap();
    assert!(s.lights.is_empty());
    // [render] given: per-key defaults (shadow_size 1024), not the default scene's 2048.
    assert!(!s.render.tsm && s.render.specular);
    assert_eq!(s.render.shadow_size, RenderSettings::default().shadow_size);
    assert_ne!(s.render.shadow_size, d.render.shadow_size);

    // An empty file is the default scene under another name.
    let s = Scene::from_toml_str("", Path::new("."), "empty.toml").unwrap();
    assert_eq!(
        (s.camera, s.lights, s.mesh, s.material),
        (d.camera, d.lights, d.mesh, d.material)
    );

    // Unknown sections and keys stay errors in a partial file.
    let e = err(Scene::from_toml_str(
        "[lights]\nkind = \"point\"\n",
        Path::new("."),
        "u.toml",
    ));
    assert!(e.starts_with("u.toml: ") && e.contains("lights"), "{e}");
    let e = err(Scene::from_toml_str(
        "[material]\nalbdo = [1.0, 1.0, 1.0]\n",
        Path::new("."),
        "u.toml",
    ));
    assert!(e.starts_with("u.toml: ") && e.contains("albdo"), "{e}");
    // `light = []` and a [[light]] in one file is a TOML error, not a silent merge.
    let e = err(Scene::from_toml_str(
        "light = []\n[[light]]\nkind = \"point\"\nposition = [0.0, 0.0, 1.0]\nintensity = [1.0, 1.0, 1.0]\n",
        Path::new("."),
        "u.toml",
    ));
    assert!(e.starts_with("u.toml: "), "{e}");
}

#[test]
fn partial_scene_paths_resolve_against_the_file_that_gave_them() {
    let dir = temp_dir("partial-paths");
    std::fs::write(dir.join("skin.png"), b"not read while parsing").unwrap();
    let file = dir.join("look.toml");
    std::fs::write(&file, "[material]\nalbedo_map = \"skin.png\"\n").unwrap();
    let s = Scene::load(&file).unwrap();
    // The user's [material] path against the user's folder ...
    assert_eq!(s.material.albedo, AlbedoSource::Map(dir.join("skin.png")));
    // ... the inherited [mesh] path against the default scene's folder.
    assert_eq!(
        s.mesh,
        MeshSource::Obj {
            path: default_scene_dir().join("lpshead/head.obj"),
            scale: 1000.0
        }
    );
    // A user path that exists only in the default's folder is not looked for there.
    std::fs::write(&file, "[mesh]\nobj = \"lpshead/head.obj\"\n").unwrap();
    let e = err(Scene::load(&file));
    assert!(
        e.contains("look.toml: [mesh] obj = \"lpshead/head.obj\"") && e.contains("does not exist"),
        "{e}"
    );
    // A folder where a file is expected is named as a folder.
    std::fs::create_dir_all(dir.join("maps.png")).unwrap();
    std::fs::write(&file, "[material]\nalbedo_map = \"maps.png\"\n").unwrap();
    let e = err(Scene::load(&file));
    assert!(
        e.contains("[material] albedo_map = \"maps.png\"") && e.contains("is a folder"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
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
