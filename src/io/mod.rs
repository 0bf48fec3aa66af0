//! Stage 1 — files the suite reads and writes: rosbag2 MCAP bags ([`bag`]), SVG plots
//! ([`plot`]) and fast CSV number formatting ([`csv`]).

pub mod bag;
pub mod csv;
pub mod plot;
