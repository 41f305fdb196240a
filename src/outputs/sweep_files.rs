//! A sweep's files, from its sample records alone (an unsharded sweep and a merge of
//! its shards call this with the same records and so write the same bytes):
//! samples.csv, summary.json, report.md, box plots and tornado charts, and each
//! controller's worst sample as a plain scenario, `worst_<controller>.toml`.

use std::path::{Path, PathBuf};

use crate::outputs::atomic::write_bytes;
use crate::plots::study::{self as study_plots, BoxPanel};
use delta_twin_core::study::sampling::Sampler;
use delta_twin_core::study::summary::{self, Summary};
use delta_twin_core::study::sweep::{Study, SweepOutcome, SweepSpec};
use delta_twin_core::{Error, Result};

pub struct Written {
    pub summary: Summary,
    pub files: Vec<PathBuf>,
}

/// Writes sample `i` of the study as a plain scenario at `path`.
pub fn write_sample(study: &Study, spec: &SweepSpec, i: usize, path: &Path) -> Result<()> {
    if i >= spec.samples {
        return Err(Error::Input(format!("--sample {i}: the sweep has samples 0..{}", spec.samples)));
    }
    let sampler = Sampler::new(spec.method, spec.seed, spec.samples, study.spread.dimensions.len());
    let (mut scenario, _) = study.spread.sample_scenario(spec.seed, &sampler, i);
    scenario.name = Some(format!("{}_sample_{i}", study.spread.scenario.display_name()));
    let mut text = format!(
        "# Sample {i} of a {}-sample sweep of {} (seed {}, {:?}): a plain scenario; `delta-twin run` replays it.\n",
        spec.samples,
        spec.file.display(),
        spec.seed,
        spec.method
    );
    text.push_str(&study.spread.sample_document(&scenario)?);
    write_bytes(path, text.as_bytes())
}

pub fn write_all(study: &Study, spec: &SweepSpec, outcome: &SweepOutcome, dir: &Path) -> Result<Written> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Write { file: dir.into(), reason: e.to_string() })?;
    let (dims, checks) = (&study.spread.dimensions, &study.checks);
    let summary = summary::summarize(&study.spread.scenario.display_name(), spec, outcome.partial, dims, checks, &outcome.records);
    let mut files = Vec::new();
    let mut put = |name: &str, bytes: &[u8]| -> Result<()> {
        let p = dir.join(name);
        write_bytes(&p, bytes)?;
        files.push(p);
        Ok(())
    };
    put("samples.csv", summary::samples_csv(dims, checks, &outcome.records).as_bytes())?;
    let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::Runtime(e.to_string()))? + "\n";
    put("summary.json", json.as_bytes())?;

    // box plots of every goal column, the controllers side by side
    let mut columns: Vec<(&String, Vec<f64>)> = checks
        .iter()
        .map(|c| (&c.column, [c.goal.max, c.goal.min, c.goal.max_abs, c.goal.max_abs.map(|b| -b)].into_iter().flatten().collect()))
        .collect();
    columns.dedup_by(|a, b| a.0 == b.0);
    let panels: Vec<BoxPanel> = columns
        .iter()
        .map(|(col, limits)| BoxPanel {
            metric: col.to_string(),
            limits: limits.clone(),
            groups: study
                .spread
                .scenario
                .compare
                .iter()
                .enumerate()
                .map(|(k, kind)| {
                    (
                        kind.to_string(),
                        outcome
                            .records
                            .iter()
                            .filter_map(|s| s.runs.get(k))
                            .filter(|r| r.failure.is_none())
                            .filter_map(|r| r.metrics.get(*col).copied().flatten())
                            .collect(),
                    )
                })
                .collect(),
        })
        .collect();
    let mut figures = vec!["boxplots".to_string()];
    study_plots::box_plots(
        dir,
        "boxplots",
        &format!("{}: goal metrics over {} plants", summary.scenario, summary.finished_samples),
        &panels,
    )?;
    for (name, c) in &summary.controllers {
        let bars: Vec<(String, f64)> = c.strongest.iter().filter_map(|(p, r)| r.map(|r| (p.clone(), r))).collect();
        let stem = format!("tornado_{name}");
        study_plots::tornado(dir, &stem, &format!("{name}: Spearman ρ of each parameter with the goal metric it drives most"), &bars)?;
        figures.push(stem);
        // the worst sample, as a scenario `run` replays
        if let Some(w) = c.worst_sample {
            let p = dir.join(format!("worst_{name}.toml"));
            write_sample(study, spec, w, &p)?;
            files.push(p);
        }
    }
    for f in &figures {
        files.push(dir.join(format!("{f}.png")));
        files.push(dir.join(format!("{f}.svg")));
    }
    let md = summary::report_markdown(&summary, checks, &figures);
    let p = dir.join("report.md");
    write_bytes(&p, md.as_bytes())?;
    files.push(p);
    Ok(Written { summary, files })
}
