//! Grasp and tensor files.
