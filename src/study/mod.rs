//! Studies over many runs: plant uncertainty drawn from `[uncertainty]`, runs judged
//! against `[goals]`, sampled deterministically from (file, seed, N, sample index).

pub mod distribution;
pub mod goals;
pub mod outputs;
pub mod sampling;
pub mod summary;
pub mod sweep;
pub mod uncertainty;
