//! Studies over many runs: plant uncertainty drawn from `[uncertainty]`, runs judged
//! against `[goals]`, sampled deterministically from (file, seed, N, sample index);
//! and tuning, each controller optimized on one cost with one budget.

pub mod cost;
pub mod distribution;
pub mod goals;
pub mod outputs;
pub mod sampling;
pub mod summary;
pub mod sweep;
pub mod tune;
pub mod tune_outputs;
pub mod tune_space;
pub mod uncertainty;
