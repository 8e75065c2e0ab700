//! Object geometry for GAGrasp: meshes (STL, OBJ, PLY) and point clouds (PLY, NPY, XYZ) with validation, area-weighted surface
//! sampling, exact distance queries (BVH closest point, fast generalised winding number), mesh simplification by vertex clustering, a gridded
//! signed distance field with an on-disk cache, k-nearest neighbours and farthest point sampling.
//!
//! Conventions: metres; signed distance negative inside, positive outside; triangles counter-clockwise
//! seen from outside. Everything random takes an explicit seed (ChaCha8).

mod atomic;
mod error;
mod fps;
mod knn;
pub mod mass;
mod mesh;
mod mesh_io;
mod mesh_query;
pub mod npy;
mod output_lock;
mod point_cloud;
pub mod primitives;
mod sampling;
mod sdf;
mod sdf_cache;
mod shared;
mod simplify;
mod triangle;
pub mod vec3;

pub use atomic::{check_output_path, write_atomic, write_atomic_all};
pub use error::{GeomError, Result};
pub use fps::fps;
pub use knn::{knn, KnnIndex};
pub use mass::{symmetric_eigen, MassProperties};
pub use mesh::{Aabb, DegeneratePolicy, Mesh, MeshReport, MeshValidation, Watertightness};
pub use mesh_io::{load_mesh, load_mesh_with, parse_stl, write_binary_stl};
pub use mesh_query::{ClosestPoint, MeshQuery, NearestHint, SignedDistance};
pub use output_lock::OutputLock;
pub use point_cloud::{load_point_cloud, single_view_cloud, PointCloud, MIN_CLOUD_POINTS};
pub use sampling::{sample_surface, SurfaceSamples, DEFAULT_OBJECT_POINTS};
pub use sdf::{SdfOptions, SdfSample, SignedDistanceField};
pub use sdf_cache::SdfCache;
pub use shared::shared_data_dir;
pub use simplify::{cluster_vertices, TriangleSoup};
pub use triangle::{closest_point_on_triangle, solid_angle};
