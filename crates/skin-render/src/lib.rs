//! skin-render: the skin renderer (d'Eon, Luebke & Enderton 2007; GPU Gems 3 ch. 14).
//!
//! CPU side (no Vulkan): scene files ([`scene`]), meshes ([`mesh`]), materials resolved into sums
//! of Gaussians ([`material`]), specular lookup tables ([`tables`]) and CPU references for the GPU
//! tests ([`cpu_reference`]). See `README.md` for the public API.

pub mod bench;
pub mod cpu_reference;
pub mod display;
pub mod environment;
pub mod formats;
mod frame_slots;
mod frame_state;
pub mod harness;
pub mod material;
mod material_textures;
pub mod mesh;
mod passes;
/// The seams' passes, for tests that run them on their own inputs (`tests/dilate.rs`).
pub use passes::seams;
pub mod proof;
pub mod renderer;
pub mod scene;
pub mod scene_check;
pub mod screen_kernel;
pub mod tables;
mod target;
pub mod texels;
pub mod texture_gutter;
pub mod transmission;

pub use material::{MaterialError, ResolvedMaterial};
pub use mesh::{Bounds, Deformation, Mesh, MeshError, Vertex, VertexAttribute};
pub use scene::{Scene, SceneError};
pub use tables::{Table2D, TableError};
