//! Metrics: step, tracking and disturbance figures streamed as a run goes.

pub mod run_metrics;
pub mod signal;

pub use run_metrics::{compute, AxisMetrics, JointMetrics, MetricsRecorder, RunMetrics};
