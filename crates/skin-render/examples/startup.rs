//! Where `skin render`'s startup goes: the default scene (or `--scene FILE`) rendered twice with
//! validation off, printing the wall time of each step and the pipelines' creation time
//! (`Context::pipeline_creation`) and the size of the context's pipeline cache data.
//!
//! ```sh
//! cargo run -p skin-render --example startup [-- --scene s.toml]
//! ```

use std::time::Instant;

use skin_render::renderer::{FrameOptions, Renderer, RendererOptions};
use skin_render::Scene;
use skin_vk::{Context, ContextDesc, DeviceSelector, Validation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let t0 = Instant::now();
    let scene = match args.iter().position(|a| a == "--scene") {
        Some(i) => Scene::load(args.get(i + 1).ok_or("--scene needs a file")?)?,
        None => Scene::default_scene()?,
    };
    let t_scene = t0.elapsed();
    let ctx = Context::new(&ContextDesc {
        app_name: "startup".into(),
        validation: Validation::Off,
        device: DeviceSelector::default(),
    })?;
    let t_ctx = t0.elapsed();
    let options = RendererOptions {
        frames_in_flight: 1,
    };
    let mut r = Renderer::with_options(&ctx, &scene, options)?;
    let t_renderer = t0.elapsed();
    let made = ctx.pipeline_creation();
    let frame = FrameOptions {
        readback: true,
        dump_passes: false,
    };
    r.render(&ctx, 0, frame)?;
    let t_first = t0.elapsed();
    r.render(&ctx, 1, frame)?;
    let t_second = t0.elapsed();
    let all = ctx.pipeline_creation();
    let cache = ctx.pipeline_cache_data()?;
    r.destroy(&ctx);
    ctx.finish()?;
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    println!(
        "scene {:.0} ms, context {:.0} ms, renderer {:.0} ms ({} pipelines in {:.0} ms), \
         first frame {:.0} ms, second frame {:.0} ms; all pipelines {} in {:.0} ms; \
         pipeline cache data {} bytes",
        ms(t_scene),
        ms(t_ctx - t_scene),
        ms(t_renderer - t_ctx),
        made.pipelines,
        ms(made.time),
        ms(t_first - t_renderer),
        ms(t_second - t_first),
        all.pipelines,
        ms(all.time),
        cache.len()
    );
    Ok(())
}
