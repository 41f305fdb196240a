//! `delta-twin fuzzy eval|surface`: the rule base at the command line.

use clap::Subcommand;
use serde::Serialize;
use std::path::{Path, PathBuf};

use crate::cli::print_json;
use delta_twin_core::control::fuzzy::{FuzzyConfig, FuzzySystem};
use delta_twin_core::{Error, Result};

#[derive(Debug, Subcommand)]
pub enum FuzzyOp {
    /// Evaluate the rule base at normalized inputs E and EC (each clamped to the universe).
    #[command(allow_negative_numbers = true)]
    Eval {
        e: f64,
        ec: f64,
        /// A TOML file with a fuzzy rule-base section (default: the paper's).
        #[arg(long, value_name = "FILE")]
        config: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Draw the ΔKp, ΔKi, ΔKd control surfaces over the (e, ec) plane.
    Surface {
        /// Output image: .png or .svg.
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        #[arg(long, value_name = "FILE")]
        config: Option<PathBuf>,
        /// Grid points per axis.
        #[arg(long, default_value_t = 41)]
        grid: usize,
        #[arg(long)]
        json: bool,
    },
}

#[derive(Serialize)]
struct EvalOut {
    dkp: f64,
    dki: f64,
    dkd: f64,
}

/// Reads a fuzzy rule base from a TOML file: either a whole file of rule-base keys,
/// or a scenario with `[controller.fuzzy.rule_base]`.
pub fn load_config(path: &Path) -> Result<FuzzyConfig> {
    let text = delta_twin_core::read_text(path)?;
    let value: toml::Table = toml::from_str(&text).map_err(|e| delta_twin_core::config::toml_error(path, &text, e))?;
    let section =
        value.get("controller").and_then(|c| c.get("fuzzy")).and_then(|f| f.get("rule_base")).cloned().unwrap_or(toml::Value::Table(value));
    let cfg: FuzzyConfig = section.try_into().map_err(|e: toml::de::Error| Error::Scenario {
        file: path.into(),
        location: String::new(),
        key: "rule_base".into(),
        reason: e.message().to_string(),
    })?;
    Ok(cfg)
}

fn system(config: &Option<PathBuf>) -> Result<FuzzySystem> {
    let cfg = match config {
        Some(p) => load_config(p)?,
        None => FuzzyConfig::default(),
    };
    cfg.build().map_err(|e| Error::Scenario {
        file: config.clone().unwrap_or_else(|| "<built-in paper rule base>".into()),
        location: String::new(),
        key: format!("rule_base.{}", e.key),
        reason: e.reason,
    })
}

pub fn run(op: FuzzyOp) -> Result<()> {
    match op {
        FuzzyOp::Eval { e, ec, config, json } => {
            if !e.is_finite() || !ec.is_finite() {
                return Err(Error::Input("E and EC must be finite numbers".into()));
            }
            let s = system(&config)?;
            let v = s.evaluate(e, ec);
            let out = EvalOut { dkp: v[0], dki: v[1], dkd: v[2] };
            if json {
                print_json(&out);
            } else {
                println!("e = {e}, ec = {ec}:  dKp = {:.6}  dKi = {:.6}  dKd = {:.6}", out.dkp, out.dki, out.dkd);
            }
        }
        FuzzyOp::Surface { out, config, grid, json } => {
            if !(2..=400).contains(&grid) {
                return Err(Error::Input(format!("--grid {grid} must be in 2..=400")));
            }
            let s = system(&config)?;
            crate::plots::surface::write_surfaces(&s, grid, &out)?;
            if json {
                print_json(&serde_json::json!({ "out": out, "grid": grid }));
            } else {
                println!("wrote {}", out.display());
            }
        }
    }
    Ok(())
}
