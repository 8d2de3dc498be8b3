//! The screen method's separable kernel (`skin_render::screen_kernel`) against numbers known
//! without it: its weights integrate the profile's normalised 1D projection, so they sum to 1, and
//! one pass of it reproduces the profile's own edge response sum_i w_i Phi(x / sqrt v_i) / Rd at
//! every cell border; its second moment approaches the profile's sum_i w_i v_i / Rd; and the
//! follow-surface shares give a(sqrt(o^2 + dz^2)) evaluated directly from the Gaussians.

use skin_render::material::{resolve, AlbedoSource, MaterialDesc, ProfileSource};
use skin_render::screen_kernel::{focal_length_px, ScreenKernel};
use skin_shaders::interface::SCREEN_SIDE_TAPS;

fn material(profile: ProfileSource) -> Vec<(f32, [f32; 3])> {
    let desc = MaterialDesc {
        profile,
        albedo: AlbedoSource::Constant([1.0; 3]),
        normal_map: None,
        specular_map: None,
        rho_s: 0.18,
        roughness: 0.3,
        mix: 0.5,
        profile_model: None,
    };
    resolve(&desc).expect("material resolves").gaussians
}

fn deon() -> Vec<(f32, [f32; 3])> {
    material(ProfileSource::DeonSkin)
}

/// a(x) = sum_i w_i g(v_i, x) / Rd, straight from the Gaussians.
fn a(gaussians: &[(f32, [f32; 3])], x: f64, c: usize) -> f64 {
    let rd: f64 = gaussians.iter().map(|g| g.1[c] as f64).sum();
    gaussians
        .iter()
        .map(|&(v, w)| {
            let v = v as f64;
            w[c] as f64 * (-x * x / (2.0 * v)).exp() / (2.0 * std::f64::consts::PI * v).sqrt()
        })
        .sum::<f64>()
        / rd
}

#[test]
fn weights_sum_to_one_and_reproduce_the_edge_response_at_cell_borders() {
    for (label, g) in [
        ("deon-skin", deon()),
        (
            "gaussians 2",
            vec![(0.5, [0.3, 0.2, 0.1]), (4.0, [0.2, 0.1, 0.0])],
        ),
    ] {
        let k = ScreenKernel::new(&g);
        let total = k.total_weight();
        let mut worst_edge = 0.0f64;
        for j in 0..SCREEN_SIDE_TAPS {
            let border = 0.5 * (k.offsets_mm[j] + k.offsets_mm[j + 1]);
            for x in [border, -border] {
                let (got, want) = (k.discrete_edge_response(x), k.edge_response(x));
                for c in 0..3 {
                    worst_edge = worst_edge.max((got[c] - want[c]).abs());
                }
            }
        }
        eprintln!(
            "{label}: range {:.3} mm, weights sum {total:?}, max |edge - sum w_i Phi / Rd| at the \
             cell borders {worst_edge:.2e}",
            k.range_mm()
        );
        for t in total {
            assert!((t - 1.0).abs() < 1e-12, "{label}: weights sum {total:?}");
        }
        assert!(worst_edge < 1e-12, "{label}: edge error {worst_edge}");
        // The reach: 3 standard deviations of the widest Gaussian.
        let v_max = g.iter().map(|g| g.0).fold(0.0f32, f32::max) as f64;
        assert!((k.range_mm() - 3.0 * v_max.sqrt()).abs() < 1e-9);
    }
}

#[test]
fn second_moment_is_the_profiles() {
    // One pass's variance sum_k w_k o_k^2 against the normalised profile's sum_i w_i v_i / Rd. The
    // kernel cuts the widest Gaussian at 3 sigma and puts each cell's weight at its tap, so it is a
    // little low; the error is measured and bounded, for the published table and a fitted preset.
    for (label, g, tolerance) in [
        ("deon-skin", deon(), 0.03),
        (
            "skin1",
            material(ProfileSource::Preset {
                name: "skin1".into(),
                gaussian_count: 6,
            }),
            0.03,
        ),
    ] {
        let k = ScreenKernel::new(&g);
        let (got, want) = (k.second_moment(), k.profile_second_moment());
        let rel: Vec<f64> = (0..3).map(|c| got[c] / want[c] - 1.0).collect();
        eprintln!(
            "{label}: second moment {got:.4?} mm^2 vs profile {want:.4?}: relative {rel:+.4?}"
        );
        for r in &rel {
            assert!(r.abs() < tolerance, "{label}: {rel:?}");
        }
    }
}

#[test]
fn follow_surface_shares_give_the_kernel_at_the_3d_distance() {
    let g = deon();
    let k = ScreenKernel::new(&g);
    let mut worst = 0.0f64;
    for tap in 1..=SCREEN_SIDE_TAPS {
        let o = k.offsets_mm[tap];
        for c in 0..3 {
            let share_sum: f64 = (0..g.len()).map(|i| k.shares[tap][i][c]).sum();
            assert!(
                (share_sum - 1.0).abs() < 1e-12,
                "tap {tap} channel {c}: {share_sum}"
            );
            for dz in [0.1, 0.5, 1.0, 3.0] {
                let factor: f64 = g
                    .iter()
                    .enumerate()
                    .map(|(i, &(v, _))| k.shares[tap][i][c] * (-dz * dz / (2.0 * v as f64)).exp())
                    .sum();
                let want = a(&g, (o * o + dz * dz).sqrt(), c) / a(&g, o, c);
                if want > 1e-300 {
                    worst = worst.max((factor / want - 1.0).abs());
                }
            }
        }
    }
    eprintln!(
        "follow-surface factor vs a(sqrt(o^2 + dz^2)) / a(o): max relative error {worst:.2e}"
    );
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn focal_length_maps_millimetres_to_pixels() {
    // 90 degrees: tan(45) = 1, so a 512-pixel-tall image has f = 256 px (1 mm at z = 256 mm is 1 px).
    assert!((focal_length_px(90.0, 512) - 256.0).abs() < 1e-3);
    // 30 degrees: 512 / (2 tan 15) = 955.407 px.
    assert!((focal_length_px(30.0, 512) - 955.407).abs() < 0.01);
    // The uniform block carries it, the Gaussian count and Rd.
    let k = ScreenKernel::new(&deon());
    let u = k.uniforms(955.407, true);
    assert_eq!(u.params[1], 6.0);
    assert_eq!(u.params[2], 1.0);
    for c in 0..3 {
        assert!((u.rd[c] - 1.0).abs() < 1e-5, "{:?}", u.rd);
    }
}
