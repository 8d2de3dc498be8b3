//! Text (`Display`) and Graphviz (`to_dot`) dumps of a compiled plan.

use std::fmt::{self, Write as _};

use ash::vk;

use crate::access::Access;
use crate::compile::{BarrierBatch, FinalState, Plan, PlannedKind, PlannedResource, PlannedUse};

fn access_name(a: Access) -> String {
    match a {
        Access::ImageRead(x) => format!("read {x:?}"),
        Access::ImageWrite(x) => format!("write {x:?}"),
        Access::BufferRead(x) => format!("read {x:?}"),
        Access::BufferWrite(x) => format!("write {x:?}"),
    }
}

/// ash prints empty flags as ""; say NONE.
fn st(s: vk::PipelineStageFlags2) -> String {
    if s.is_empty() {
        "NONE".into()
    } else {
        format!("{s:?}")
    }
}

fn ac(a: vk::AccessFlags2) -> String {
    if a.is_empty() {
        "NONE".into()
    } else {
        format!("{a:?}")
    }
}

fn fmt_batch(f: &mut fmt::Formatter<'_>, plan: &Plan, batch: &BarrierBatch) -> fmt::Result {
    for b in &batch.images {
        writeln!(
            f,
            "    barrier {}: {:?} -> {:?}; {} / {} -> {} / {}; aspect {:?}",
            plan.resources[b.resource as usize].name,
            b.old_layout,
            b.new_layout,
            st(b.src_stage),
            ac(b.src_access),
            st(b.dst_stage),
            ac(b.dst_access),
            b.aspect
        )?;
    }
    for b in &batch.buffers {
        writeln!(
            f,
            "    barrier {}: {} / {} -> {} / {}",
            plan.resources[b.resource as usize].name,
            st(b.src_stage),
            ac(b.src_access),
            st(b.dst_stage),
            ac(b.dst_access)
        )?;
    }
    Ok(())
}

fn fmt_use(f: &mut fmt::Formatter<'_>, plan: &Plan, u: &PlannedUse) -> fmt::Result {
    let name = &plan.resources[u.resource as usize].name;
    match u.produces() {
        Some(v) => writeln!(
            f,
            "    {} {name} v{} -> v{v}",
            access_name(u.access),
            u.version
        ),
        None => writeln!(f, "    {} {name} v{}", access_name(u.access), u.version),
    }
}

fn fmt_resource(
    f: &mut fmt::Formatter<'_>,
    plan: &Plan,
    i: usize,
    r: &PlannedResource,
) -> fmt::Result {
    let origin = if r.imported { "imported" } else { "transient" };
    match &r.kind {
        PlannedKind::Image { info, usage, .. } => write!(
            f,
            "  #{i} {} {origin} image {}x{} {:?} mips {} usage {:?}",
            r.name, info.width, info.height, info.format, info.mip_levels, usage
        )?,
        PlannedKind::Buffer { info, usage } => write!(
            f,
            "  #{i} {} {origin} buffer {} bytes usage {:?}",
            r.name, info.size, usage
        )?,
    }
    write!(f, "; versions 0..={}", r.last_version)?;
    match (r.first_use, r.last_use) {
        (Some(a), Some(b)) => write!(f, "; used by passes {a}..={b}")?,
        _ => write!(f, "; unused")?,
    }
    if let Some(p) = r.physical {
        write!(f, "; image {p}")?;
    }
    if let Some(prev) = r.alias_of {
        write!(f, " (after {})", plan.resources[prev as usize].name)?;
    }
    match r.final_state {
        FinalState::Image(s) => writeln!(
            f,
            "; ends {:?} / {} / {}",
            s.layout,
            st(s.stage),
            ac(s.access)
        ),
        FinalState::Buffer(s) => writeln!(f, "; ends {} / {}", st(s.stage), ac(s.access)),
        FinalState::Discarded => writeln!(f),
    }
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "render graph {:016x}: {} passes, {} culled, {} barriers",
            self.hash,
            self.passes.len(),
            self.culled.len(),
            self.barrier_count()
        )?;
        writeln!(f, "resources:")?;
        for (i, r) in self.resources.iter().enumerate() {
            fmt_resource(f, self, i, r)?;
        }
        const MIB: f64 = 1024.0 * 1024.0;
        writeln!(
            f,
            "transient images: {} device image(s) for {} transient(s), {:.1} MiB ({:.1} MiB \
             unaliased); imported images {:.1} MiB",
            self.images.len(),
            self.images.iter().map(|p| p.members.len()).sum::<usize>(),
            self.transient_image_bytes() as f64 / MIB,
            self.unaliased_transient_image_bytes() as f64 / MIB,
            self.imported_image_bytes() as f64 / MIB
        )?;
        writeln!(f, "passes:")?;
        for (pos, p) in self.passes.iter().enumerate() {
            let deps: Vec<String> = p.depends_on.iter().map(|d| d.to_string()).collect();
            writeln!(
                f,
                "  {pos} {}{} (after: {})",
                p.name,
                if p.side_effect { " [side effect]" } else { "" },
                if deps.is_empty() {
                    "-".to_owned()
                } else {
                    deps.join(", ")
                }
            )?;
            fmt_batch(f, self, &p.barriers)?;
            for u in &p.uses {
                fmt_use(f, self, u)?;
            }
        }
        for c in &self.culled {
            writeln!(f, "culled: {} (declared #{})", c.name, c.decl_index)?;
        }
        if !self.final_barriers.is_empty() {
            writeln!(f, "final barriers:")?;
            fmt_batch(f, self, &self.final_barriers)?;
        }
        Ok(())
    }
}

fn dot_escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

impl Plan {
    /// Graphviz: passes are boxes (culled ones dashed), resource versions are ellipses,
    /// edges are reads (version -> pass) and writes (pass -> new version).
    pub fn to_dot(&self) -> String {
        let mut s = String::from(
            "digraph render_graph {\n  rankdir=LR;\n  node [fontname=\"monospace\"];\n",
        );
        let mut versions = std::collections::BTreeSet::new();
        let mut edges = String::new();
        let passes = self
            .passes
            .iter()
            .map(|p| (p.decl_index, &p.name, &p.uses, Some(p.barriers.len())))
            .chain(
                self.culled
                    .iter()
                    .map(|c| (c.decl_index, &c.name, &c.uses, None)),
            );
        for (i, name, uses, barriers) in passes {
            let (style, label) = match barriers {
                Some(n) => ("solid", format!("{}\\n{} barrier(s)", dot_escape(name), n)),
                None => ("dashed", format!("{}\\nculled", dot_escape(name))),
            };
            let _ = writeln!(s, "  p{i} [shape=box, style={style}, label=\"{label}\"];");
            for u in uses {
                let acc = dot_escape(&access_name(u.access));
                if u.access.reads_version() {
                    versions.insert((u.resource, u.version));
                    let _ = writeln!(
                        edges,
                        "  r{}v{} -> p{i} [label=\"{acc}\"];",
                        u.resource, u.version
                    );
                }
                if let Some(v) = u.produces() {
                    versions.insert((u.resource, v));
                    let _ = writeln!(edges, "  p{i} -> r{}v{v} [label=\"{acc}\"];", u.resource);
                }
            }
        }
        for (r, v) in versions {
            let name = dot_escape(&self.resources[r as usize].name);
            let _ = writeln!(s, "  r{r}v{v} [shape=ellipse, label=\"{name} v{v}\"];");
        }
        s.push_str(&edges);
        for (r, res) in self
            .resources
            .iter()
            .enumerate()
            .filter(|(_, r)| r.exported)
        {
            let label = match res.final_state {
                FinalState::Image(st) => format!("{:?}", st.layout),
                FinalState::Buffer(b) => ac(b.access),
                FinalState::Discarded => continue,
            };
            let _ = writeln!(
                s,
                "  export{r} [shape=doublecircle, label=\"export\"];\n  r{r}v{} -> export{r} [label=\"{}\"];",
                res.last_version,
                dot_escape(&label)
            );
        }
        s.push_str("}\n");
        s
    }
}
