//! Stage 1 — files the suite reads and writes: rosbag2 MCAP bags ([`bag`]), SVG plots
//! ([`plot`]), fast CSV number formatting ([`csv`]) and NumPy arrays ([`npy`]).

pub mod bag;
pub mod csv;
pub mod npy;
pub mod plot;
