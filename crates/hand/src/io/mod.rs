//! Grasp and tensor files: a pickle reader/writer, torch `.pt` checkpoints, MultiDex grasp files,
//! the project's JSON grasp file, and NumPy `.npy` / `.npz`.

mod by_extension;
mod grasp_file;
mod multidex;
mod pickle;
mod torch;

pub use by_extension::{multidex_file, read_grasp_file, write_grasp_file};
pub use geom::npy::{npy_f64, npy_strings, parse_npy, read_npy, read_npz, write_npz, NpyArray};
pub use grasp_file::{GraspFile, LAYOUT_MULTIDEX33};
pub use multidex::{MultiDexFile, MultiDexItem};
pub use pickle::{read_pickle, write_pickle, Pickle};
pub use torch::{DType, TensorRef, TorchFile, TorchWriter};
