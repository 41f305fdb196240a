//! Reading a log: its header (the file's `#` lines, or a sidecar), its columns by
//! canonical name, each row checked. Every refusal names the file, the column and the
//! row (`Error::Log`), and counts become angles through the model's encoders.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use super::columns::{self, axes};
use super::header::LogHeader;
use crate::config::toml_error;
use crate::error::{Error, Result};
use crate::model::DeltaModel;
use crate::plant::EncoderLocation;
use crate::signals::ReferenceSample;

/// Per sample, three axes.
pub type AxisSeries = Vec<[f64; 3]>;

/// The commanded joint references, with their rates and accelerations: the log's, or
/// by central differences where it has none.
#[derive(Debug, Clone, PartialEq)]
pub struct JointReferenceLog {
    pub theta: AxisSeries,
    pub rate: AxisSeries,
    pub acceleration: AxisSeries,
}

/// A machine's log in SI: angles in rad (θ convention, the encoders' counts through the
/// model's resolutions), currents in A, voltages in V.
#[derive(Debug, Clone)]
pub struct MachineLog {
    pub source: PathBuf,
    pub header: LogHeader,
    /// The model the header names, resolved.
    pub model_path: PathBuf,
    pub t_s: Vec<f64>,
    pub motor_rad: Option<AxisSeries>,
    pub arm_rad: Option<AxisSeries>,
    pub current_a: Option<AxisSeries>,
    pub voltage_v: Option<AxisSeries>,
    pub reference: Option<JointReferenceLog>,
    pub work_reference: Option<Vec<ReferenceSample>>,
    pub jet: Option<Vec<bool>>,
}

/// A log error at a row (its number among the data rows, and its line in the file).
fn err(file: &Path, at: Option<(usize, u64)>, column: &str, reason: impl Into<String>) -> Error {
    Error::Log {
        file: file.into(),
        at: at.map(|(r, l)| format!("row {r} (line {l}): ")).unwrap_or_default(),
        column: column.into(),
        reason: reason.into(),
    }
}

/// The header in the file's leading `#` lines, as TOML with the lines where they were.
fn leading_header(path: &Path, input: impl std::io::Read) -> Result<String> {
    use std::io::BufRead;
    let mut out = String::new();
    for line in std::io::BufReader::new(input).lines() {
        let line = line.map_err(|e| Error::Read { file: path.into(), reason: e.to_string() })?;
        let Some(rest) = line.trim_start().strip_prefix('#') else { break };
        out.push_str(rest.strip_prefix(' ').unwrap_or(rest));
        out.push('\n');
    }
    Ok(out)
}

/// A reader that remembers the last byte it passed on: whether the input ended with a
/// line end.
struct LastByte<R> {
    inner: R,
    last: Option<u8>,
}

impl<R: std::io::Read> std::io::Read for LastByte<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if n > 0 {
            self.last = Some(buf[n - 1]);
        }
        Ok(n)
    }
}

/// One canonical column found in the file: its index, the file's own name, the transform.
struct Found {
    index: usize,
    name: String,
    scale: f64,
    offset: f64,
}

impl MachineLog {
    /// Reads `path`, its header from its own `#` lines or from `sidecar`.
    pub fn load(path: &Path, sidecar: Option<&Path>) -> Result<Self> {
        let (header_file, header_text) = match sidecar {
            Some(s) => (s.to_path_buf(), crate::read_text(s)?),
            None => (path.to_path_buf(), leading_header(path, crate::open_stream(path)?)?),
        };
        if header_text.trim().is_empty() {
            return Err(err(
                path,
                None,
                "<header>",
                "has no header (`# model = …`, `# sample_rate_hz = …`, `# encoders = […]` lines) and no sidecar (--map FILE.toml)",
            ));
        }
        let header: LogHeader = toml::from_str(&header_text).map_err(|e| toml_error(&header_file, &header_text, e))?;
        header.validate().map_err(|(key, reason)| Error::Scenario { file: header_file.clone(), location: String::new(), key, reason })?;
        let model_path = header.model_path(&header_file);
        let model = DeltaModel::load(&model_path)?;
        Self::parse(path, std::io::BufReader::new(crate::open_stream(path)?), header, model_path, &model)
    }

    /// A log held in memory (one the twin wrote for a study), named `source`, with its
    /// `#` header, on `model` (loaded from `model_path`).
    pub fn from_text(source: &Path, text: &str, model_path: &Path, model: &DeltaModel) -> Result<Self> {
        let header_text = leading_header(source, text.as_bytes())?;
        let header: LogHeader = toml::from_str(&header_text).map_err(|e| toml_error(source, &header_text, e))?;
        header.validate().map_err(|(key, reason)| Error::Scenario { file: source.into(), location: String::new(), key, reason })?;
        Self::parse(source, text.as_bytes(), header, model_path.to_path_buf(), model)
    }

    fn parse(path: &Path, input: impl std::io::Read, header: LogHeader, model_path: PathBuf, model: &DeltaModel) -> Result<Self> {
        let input = LastByte { inner: input, last: None };
        let mut csv = csv::ReaderBuilder::new().comment(Some(b'#')).trim(csv::Trim::All).from_reader(input);
        let names: Vec<String> =
            csv.headers().map_err(|e| err(path, None, "<header row>", e.to_string()))?.iter().map(String::from).collect();
        if let Some((k, n)) = names.iter().enumerate().find(|(k, n)| names[..*k].contains(n)) {
            return Err(err(path, None, n, format!("appears twice in the header row (column {})", k + 1)));
        }
        let mut found: Vec<(String, Found)> = Vec::new();
        for canonical in columns::all() {
            let (source, (scale, offset)) = header.source(&canonical);
            match names.iter().position(|n| *n == source) {
                Some(index) => found.push((canonical, Found { index, name: source, scale, offset })),
                None if header.columns.contains_key(&canonical) => {
                    return Err(err(
                        path,
                        None,
                        &source,
                        format!("is what `columns.{canonical}` maps from, but the file has no such column"),
                    ))
                }
                None => {}
            }
        }
        let has = |c: &str| found.iter().any(|(n, _)| n == c);
        if !has(columns::TIME) {
            return Err(err(path, None, columns::TIME, "is missing: a log needs its time column (s)"));
        }
        // a per-axis quantity comes with all three axes or not at all
        for stem in columns::PER_AXIS {
            let cols = axes(stem);
            if let Some(missing) = cols.iter().find(|c| !has(c)).filter(|_| cols.iter().any(|c| has(c))) {
                return Err(err(path, None, missing, format!("is missing while {stem}'s other axes are there")));
            }
        }
        for group in columns::WORK_REFERENCE {
            if let Some(missing) = group.iter().find(|c| !has(c)).filter(|_| group.iter().any(|c| has(c))) {
                return Err(err(path, None, missing, "is missing while the other axes of the work reference are there"));
            }
        }
        for location in &header.encoders {
            let (counts, rad) = encoder_stems(*location);
            if !has(&axes(counts)[0]) && !has(&axes(rad)[0]) {
                return Err(err(
                    path,
                    None,
                    &axes(counts)[0],
                    format!(
                        "is missing: the header's encoders name \"{}\", so the log needs {counts}_1..3 or {rad}_1..3",
                        location_name(*location)
                    ),
                ));
            }
        }

        // the rows
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); found.len()];
        let mut lines = Vec::new();
        for (r, record) in csv.records().enumerate() {
            let row = r + 1;
            let record = record.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                match e.kind() {
                    // a row short of fields names the first column it lacks
                    csv::ErrorKind::UnequalLengths { expected_len, len, .. } if (*len as usize) < names.len() => err(
                        path,
                        Some((row, line)),
                        &names[*len as usize],
                        format!("is missing: the row has {len} of the header row's {expected_len} fields (a line cut short?)"),
                    ),
                    csv::ErrorKind::UnequalLengths { expected_len, len, .. } => err(
                        path,
                        Some((row, line)),
                        names.last().map_or("<row>", |n| n.as_str()),
                        format!("is followed by more fields: the row has {len}, the header row {expected_len}"),
                    ),
                    csv::ErrorKind::Utf8 { .. } => err(path, Some((row, line)), "<row>", "is not UTF-8 text"),
                    _ => err(path, Some((row, line)), "<row>", "cannot be read as a CSV row"),
                }
            })?;
            let line = record.position().map_or(0, |p| p.line());
            for (k, (_, f)) in found.iter().enumerate() {
                let field = record.get(f.index).unwrap_or("");
                let v: f64 = match field {
                    "" => return Err(err(path, Some((row, line)), &f.name, "is empty")),
                    s => s.parse().map_err(|_| err(path, Some((row, line)), &f.name, format!("`{s}` is not a number")))?,
                };
                if !v.is_finite() {
                    return Err(err(path, Some((row, line)), &f.name, format!("is {v}, not a finite number")));
                }
                values[k].push(v * f.scale + f.offset);
            }
            lines.push(line);
        }
        // a file cut while it was written ends inside its last row, whose last number may
        // then be cut short and still parse: a log must end with a line end
        if csv.get_ref().last.is_some_and(|b| b != b'\n') {
            let row = lines.len();
            return Err(err(
                path,
                lines.last().map(|l| (row, *l)),
                names.last().map_or("<row>", |n| n.as_str()),
                "ends the file with no line end: the file may have been cut while it was written, and the row's last \
                 number with it; a whole log ends with a newline (add one if the row is whole)",
            ));
        }
        let column = |c: &str| found.iter().position(|(n, _)| n == c).map(|k| (&found[k].1, &values[k]));
        let at = |k: usize| Some((k + 1, lines[k]));

        let (time_found, t) = column(columns::TIME).expect("checked above");
        let t = t.clone();
        if t.len() < 2 {
            return Err(err(path, None, &time_found.name, format!("has {} samples; a log needs at least two", t.len())));
        }
        let period = 1.0 / header.sample_rate_hz;
        if let Some(k) = (1..t.len()).find(|k| t[*k] <= t[k - 1]) {
            return Err(err(path, at(k), &time_found.name, format!("time goes from {} s back to {} s: it must increase", t[k - 1], t[k])));
        }
        let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        steps.sort_by(f64::total_cmp);
        let median = steps[steps.len() / 2];
        if (median / period - 1.0).abs() > 0.01 {
            return Err(err(
                path,
                None,
                &time_found.name,
                format!(
                    "the samples are {:.6} ms apart, but the header's sample_rate_hz = {} says {:.6} ms",
                    median * 1e3,
                    header.sample_rate_hz,
                    period * 1e3
                ),
            ));
        }
        if let Some(k) = (1..t.len()).find(|k| t[*k] - t[k - 1] > 1.5 * period) {
            return Err(err(
                path,
                at(k),
                &time_found.name,
                format!("a gap of {:.3} ms after t = {} s (one sample is {:.3} ms)", (t[k] - t[k - 1]) * 1e3, t[k - 1], period * 1e3),
            ));
        }

        let series = |stem: &str| -> Option<AxisSeries> {
            let cols = axes(stem);
            let got: Vec<&Vec<f64>> = cols.iter().filter_map(|c| column(c).map(|(_, v)| v)).collect();
            (got.len() == 3).then(|| (0..t.len()).map(|k| [got[0][k], got[1][k], got[2][k]]).collect())
        };
        let actuators = &model.mechanism.actuators;
        let encoder = |location: EncoderLocation| -> Result<Option<AxisSeries>> {
            let (counts_stem, rad_stem) = encoder_stems(location);
            if let Some(rad) = series(rad_stem) {
                return Ok(Some(rad));
            }
            let Some(counts) = series(counts_stem) else { return Ok(None) };
            let per_count = location.rad_per_count(actuators);
            for i in 0..3 {
                let name = &column(&axes(counts_stem)[i]).expect("a present axis").0.name;
                if !per_count[i].is_finite() {
                    return Err(err(path, None, name, format!("the model has no {} encoder on arm {}", location_name(location), i + 1)));
                }
                let range = match location {
                    EncoderLocation::Motor => (-(2f64.powi(31)), 2f64.powi(31)),
                    EncoderLocation::Arm => (0.0, actuators[i].arm_encoder.as_ref().map_or(0.0, |e| e.counts_per_rev as f64)),
                };
                if let Some(k) = (0..counts.len()).find(|k| !(counts[*k][i] >= range.0 && counts[*k][i] < range.1)) {
                    let what = match location {
                        EncoderLocation::Motor => "a 32-bit incremental count".to_string(),
                        EncoderLocation::Arm => format!("{} ({})", columns::ARM_COUNTS_RANGE_NOTE, range.1),
                    };
                    return Err(err(path, at(k), name, format!("{} counts is outside the encoder's range: {what}", counts[k][i])));
                }
            }
            let full = [0, 1, 2].map(|i| actuators[i].arm_encoder.as_ref().map_or(0.0, |e| e.counts_per_rev as f64));
            Ok(Some(
                counts
                    .iter()
                    .map(|c| {
                        [0, 1, 2].map(|i| match location {
                            EncoderLocation::Motor => c[i] * per_count[i],
                            // a single-turn count past half a turn is an arm above the base plane
                            EncoderLocation::Arm => (if c[i] >= full[i] / 2.0 { c[i] - full[i] } else { c[i] }) * per_count[i],
                        })
                    })
                    .collect(),
            ))
        };
        let motor_rad = encoder(EncoderLocation::Motor)?;
        let arm_rad = encoder(EncoderLocation::Arm)?;

        let axes_derivative = |x: &AxisSeries| -> AxisSeries {
            differentiate(&t, &x.iter().map(|v| Vector3::from(*v)).collect::<Vec<_>>()).into_iter().map(Into::into).collect()
        };
        let reference = series(columns::REFERENCE).map(|theta| {
            let rate = series(columns::REFERENCE_RATE).unwrap_or_else(|| axes_derivative(&theta));
            let acceleration = series(columns::REFERENCE_ACCELERATION).unwrap_or_else(|| axes_derivative(&rate));
            JointReferenceLog { theta, rate, acceleration }
        });
        let work = |g: usize| -> Option<Vec<Vector3<f64>>> {
            let got: Vec<&Vec<f64>> = columns::WORK_REFERENCE[g].iter().filter_map(|c| column(c).map(|(_, v)| v)).collect();
            (got.len() == 3).then(|| (0..t.len()).map(|k| Vector3::new(got[0][k], got[1][k], got[2][k])).collect())
        };
        let work_reference = work(0).map(|position| {
            let velocity = work(1).unwrap_or_else(|| differentiate(&t, &position));
            let acceleration = work(2).unwrap_or_else(|| differentiate(&t, &velocity));
            (0..t.len()).map(|k| ReferenceSample { position: position[k], velocity: velocity[k], acceleration: acceleration[k] }).collect()
        });
        let jet = match column(columns::JET) {
            None => None,
            Some((f, v)) => {
                if let Some(k) = v.iter().position(|x| *x != 0.0 && *x != 1.0) {
                    return Err(err(path, at(k), &f.name, format!("{} is not a valve state (0 closed, 1 open)", v[k])));
                }
                Some(v.iter().map(|x| *x == 1.0).collect())
            }
        };
        Ok(MachineLog {
            source: path.to_path_buf(),
            header,
            model_path,
            current_a: series(columns::CURRENT),
            voltage_v: series(columns::VOLTAGE),
            t_s: t,
            motor_rad,
            arm_rad,
            reference,
            work_reference,
            jet,
        })
    }

    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// From the first sample to the last (s).
    pub fn duration_s(&self) -> f64 {
        self.t_s[self.len() - 1] - self.t_s[0]
    }

    pub fn encoder(&self, location: EncoderLocation) -> Option<&AxisSeries> {
        match location {
            EncoderLocation::Motor => self.motor_rad.as_ref(),
            EncoderLocation::Arm => self.arm_rad.as_ref(),
        }
    }

    /// The error for a quantity `purpose` needs and this log lacks.
    pub fn lacks(&self, column: &str, purpose: &str) -> Error {
        err(&self.source, None, column, format!("is missing: {purpose}"))
    }

    /// The error for a log that ends before `needed_s` (an experiment's length).
    pub fn check_covers(&self, needed_s: f64, what: &str) -> Result<()> {
        let period = 1.0 / self.header.sample_rate_hz;
        match self.duration_s() + 0.5 * period >= needed_s {
            true => Ok(()),
            false => Err(err(
                &self.source,
                None,
                columns::TIME,
                format!("the log lasts {:.3} s, shorter than {what} ({needed_s:.3} s)", self.duration_s()),
            )),
        }
    }
}

fn encoder_stems(location: EncoderLocation) -> (&'static str, &'static str) {
    match location {
        EncoderLocation::Motor => (columns::MOTOR_COUNTS, columns::MOTOR_RAD),
        EncoderLocation::Arm => (columns::ARM_COUNTS, columns::ARM_RAD),
    }
}

fn location_name(location: EncoderLocation) -> &'static str {
    match location {
        EncoderLocation::Motor => "motor",
        EncoderLocation::Arm => "arm",
    }
}

/// Central differences (one-sided at the ends).
fn differentiate(t: &[f64], x: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let n = x.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            (x[b] - x[a]) / (t[b] - t[a])
        })
        .collect()
}
