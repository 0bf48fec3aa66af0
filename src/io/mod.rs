//! Stage 1 — files the suite reads and writes: rosbag2 MCAP bags ([`bag`]) and SVG plots
//! ([`plot`]).

pub mod bag;
pub mod plot;
