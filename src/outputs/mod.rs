//! Files the commands write: atomically (a failed run never leaves a half-written file
//! over an older good one), the CSV streamed to disk, a sweep's and a tune's files, and
//! the FMU archive.

pub mod atomic;
pub mod csv;
pub mod fmu_archive;
pub mod machine_log;
pub mod sweep_files;
pub mod tune_files;
