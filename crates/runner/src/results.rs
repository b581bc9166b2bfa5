//! Sweep results: one JSON line per finished cell ([`CellRecord`]), the cell key that identifies
//! a cell across runs, shards and merges, reading JSON-lines files that a kill may have cut
//! short, appending whole lines, and the aggregate over seeds ([`AggregateRecord`]: mean and 95%
//! Student-t confidence interval of every metric).
//!
//! Every record is flat (numbers stay numbers; only `params` is a small object) so that
//! `pandas.read_json(path, lines=True)` loads it as is. NaN and ±∞ are written as JSON `null`
//! and read back as NaN.

use crate::stats;
use serde::{Deserialize, Deserializer, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Reads a number that may be `null` (NaN or ±∞ when written) as NaN.
fn f64_or_nan<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// A metric a record does not have (records written before it existed): NaN, written as null.
/// Russian roulette from the first bounce, the default of records written before the option.
fn first_bounce() -> u32 {
    1
}

fn not_measured() -> f64 {
    f64::NAN
}

/// Estimates lost in a render, as the sidecar's `lost` object (see `transport::Lost`):
/// non-finite strategy estimates dropped, and estimates of paths whose scheme gave all valid
/// strategies weight zero (`weightless`) or whose raw weights summed to infinity (`overflow`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LostRecord {
    pub nonfinite: u64,
    pub weightless: u64,
    pub overflow: u64,
}

impl From<transport::Lost> for LostRecord {
    fn from(l: transport::Lost) -> Self {
        LostRecord {
            nonfinite: l.nonfinite,
            weightless: l.weightless,
            overflow: l.overflow,
        }
    }
}

/// `""`, or `", estimates lost: N non-finite, …"` for messages.
pub fn describe_lost(l: &transport::Lost) -> String {
    if l.total() == 0 {
        return String::new();
    }
    format!(
        ", estimates lost: {} non-finite, {} weightless, {} overflowing",
        l.nonfinite, l.weightless, l.overflow
    )
}

impl CellRecord {
    /// Whether the record predates the perceptual metrics (`flip`, `ssim`, `rel_mse_trimmed`
    /// read as NaN: it was written by an older grdf).
    pub fn lacks_perceptual_metrics(&self) -> bool {
        self.measure == "image"
            && self.flip.is_nan()
            && self.ssim.is_nan()
            && self.rel_mse_trimmed.is_nan()
    }

    pub fn lost(&self) -> transport::Lost {
        transport::Lost {
            nonfinite: self.lost_nonfinite,
            weightless: self.lost_weightless,
            overflow: self.lost_overflow,
        }
    }
}

/// One finished cell of a sweep: a render of one scene with one scheme, one budget and one seed,
/// compared with the scene's reference. Field by field in `experiments/README.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellRecord {
    /// Name of the experiment that produced the record.
    pub experiment: String,
    /// Index of the cell in the experiment's fixed enumeration (scenes × schemes × roulette
    /// depths × seeds × budgets, budgets varying fastest).
    pub cell: u64,
    /// Scene file as written in the experiment.
    pub scene: String,
    /// The scene file's stem (also the reference's name).
    pub scene_name: String,
    /// SHA-256 of the scene file and the OBJ/MTL files it references.
    pub scene_hash: String,
    pub width: u32,
    pub height: u32,
    /// Canonical scheme string, e.g. `extended-pt:w=0.5`.
    pub scheme: String,
    /// The scheme's name without parameters, e.g. `extended-pt`.
    pub scheme_family: String,
    /// The scheme's parameters as numbers, booleans or strings.
    pub params: BTreeMap<String, serde_json::Value>,
    /// `spp`, `rays` or `seconds`.
    pub budget_kind: String,
    /// The budget asked for, in units of `budget_kind`.
    pub budget: f64,
    pub seed: u64,
    pub max_depth: i32,
    /// Segments before Russian roulette applies (records written before the option: 1).
    #[serde(default = "first_bounce")]
    pub roulette_depth: u32,
    pub sampler: String,
    /// Samples per pixel rendered (whole passes).
    pub spp: u32,
    /// Rays traced: camera + eye extension + light extension + shadow.
    pub rays: u64,
    pub rays_camera: u64,
    pub rays_eye_extension: u64,
    pub rays_light_extension: u64,
    pub rays_shadow: u64,
    pub wall_seconds: f64,
    /// CPU seconds of the process (all threads) spent on this cell's render.
    pub cpu_seconds: f64,
    pub threads: usize,
    /// Mean over pixels and channels of `(x−r)²`.
    #[serde(deserialize_with = "f64_or_nan")]
    pub mse: f64,
    /// Mean over pixels and channels of `(x−r)²/(r²+ε)`, ε = 0.01.
    #[serde(deserialize_with = "f64_or_nan")]
    pub rel_mse: f64,
    /// `rel_mse` without the 0.1 % of pixels (⌊pixels/1000⌋, `trimmed_pixels`) of largest
    /// per-pixel relative squared error. The metrics from here to `display_exposure` came
    /// with grdf's perceptual metrics; records written before read as null (NaN) and 0.
    #[serde(default = "not_measured", deserialize_with = "f64_or_nan")]
    pub rel_mse_trimmed: f64,
    #[serde(default)]
    pub trimmed_pixels: u64,
    /// Mean HDR-ꟻLIP error against the reference (0 identical … 1), at `flip_ppd` pixels per
    /// degree, over the exposures `flip_start_exposure` … `flip_stop_exposure` (stops,
    /// `flip_exposures` of them) that HDR-ꟻLIP derives from the reference.
    #[serde(default = "not_measured", deserialize_with = "f64_or_nan")]
    pub flip: f64,
    #[serde(default = "not_measured", deserialize_with = "f64_or_nan")]
    pub flip_ppd: f64,
    #[serde(default = "not_measured", deserialize_with = "f64_or_nan")]
    pub flip_start_exposure: f64,
    #[serde(default = "not_measured", deserialize_with = "f64_or_nan")]
    pub flip_stop_exposure: f64,
    #[serde(default)]
    pub flip_exposures: u32,
    /// SSIM of the render and the reference tone mapped at `display_exposure` stops (the
    /// figures' exposure), 1 = identical.
    #[serde(default = "not_measured", deserialize_with = "f64_or_nan")]
    pub ssim: f64,
    #[serde(default = "not_measured", deserialize_with = "f64_or_nan")]
    pub display_exposure: f64,
    /// Mean over pixels of `x−r`, red channel.
    #[serde(deserialize_with = "f64_or_nan")]
    pub bias_r: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub bias_g: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub bias_b: f64,
    /// Estimates lost in the render (see `transport::Lost`): counted, never silent. (Older
    /// results have `nonfinite_samples` instead and read as zero here.)
    #[serde(default)]
    pub lost_nonfinite: u64,
    #[serde(default)]
    pub lost_weightless: u64,
    #[serde(default)]
    pub lost_overflow: u64,
    /// Pixels of the image with a non-finite channel (left out of the metrics).
    pub nonfinite_pixels: u64,
    /// `1/(rel_mse · rays)`.
    #[serde(deserialize_with = "f64_or_nan")]
    pub efficiency_rays: f64,
    /// `1/(rel_mse · cpu_seconds)`.
    #[serde(deserialize_with = "f64_or_nan")]
    pub efficiency_seconds: f64,
    /// Samples per pixel of the reference the metrics were computed against.
    pub reference_spp: u32,
    pub reference_estimator: String,
    pub grdf_version: String,
    /// `image` (older records, which lack the field, are images) or `flux`: then the errors
    /// are of the sensors' flux (`mse`, `rel_mse` = `rel_mse_trimmed`: means over sensors and
    /// channels of `(Φ−Φref)²` and `((Φ−Φref)/Φref)²`; `bias_*`: means of `Φ−Φref`;
    /// `width` = sensors, `height` = 1, `spp` = the most passes of 256 samples any sensor
    /// took), `flip` and `ssim` are not measured (null), and `sensors` lists every sensor.
    #[serde(default = "image_measure")]
    pub measure: String,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sensors: Vec<CellSensor>,
    /// A learning scheme's pilot and direct estimates (absent for static schemes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learning: Option<LearningRecord>,
}

fn image_measure() -> String {
    "image".into()
}

/// What a learning scheme did in a render (`crate::learn` in transport): the pilot's share of
/// the budget and its passes, whether its samples stayed in the image, and for optimal MIS
/// the pixel-lengths estimated directly and those that fell back to balance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearningRecord {
    pub pilot_share: f64,
    pub pilot_spp: u32,
    pub pilot_in_image: bool,
    pub direct_estimates: u64,
    pub fallbacks: u64,
    /// Bytes of the per-pixel statistics and factors.
    pub memory_bytes: u64,
}

impl LearningRecord {
    pub fn of(render: &transport::Render<'_>, share: f64) -> Option<LearningRecord> {
        let r = render.learning_report()?;
        Some(LearningRecord {
            pilot_share: share,
            pilot_spp: r.pilot_passes,
            pilot_in_image: r.pilot_in_image,
            direct_estimates: r.solved,
            fallbacks: r.fallbacks,
            memory_bytes: r.bytes,
        })
    }
}

/// One sensor of a flux cell: its measured flux (with the batches' 95 % interval and sample
/// count) and the reference flux.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellSensor {
    pub name: String,
    pub flux: [f64; 3],
    pub ci95_low: [f64; 3],
    pub ci95_high: [f64; 3],
    pub samples: u64,
    pub reference: [f64; 3],
}

/// The fields that depend on timing (and so differ between two runs of the same cell).
pub const TIMING_FIELDS: &[&str] = &[
    "wall_seconds",
    "cpu_seconds",
    "efficiency_seconds",
    "threads",
];

/// What identifies a cell across runs, shards and merges.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CellKey {
    pub scene: String,
    pub scene_hash: String,
    pub width: u32,
    pub height: u32,
    pub scheme: String,
    pub budget_kind: String,
    /// `f64::to_bits` of the budget (exact, as JSON round-trips f64 exactly).
    pub budget_bits: u64,
    pub seed: u64,
    pub max_depth: i32,
    pub roulette_depth: u32,
    pub sampler: String,
}

impl std::fmt::Display for CellKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} / {} / {} {} / seed {} / max_depth {} / roulette_depth {} / {}",
            self.scene,
            self.scheme,
            f64::from_bits(self.budget_bits),
            self.budget_kind,
            self.seed,
            self.max_depth,
            self.roulette_depth,
            self.sampler
        )
    }
}

/// What groups cells over seeds in the aggregate.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GroupKey {
    pub scene: String,
    pub scene_hash: String,
    pub scheme: String,
    pub budget_kind: String,
    pub budget_bits: u64,
    pub max_depth: i32,
    pub roulette_depth: u32,
    pub sampler: String,
    pub width: u32,
    pub height: u32,
}

impl CellRecord {
    pub fn key(&self) -> CellKey {
        CellKey {
            scene: self.scene.clone(),
            scene_hash: self.scene_hash.clone(),
            width: self.width,
            height: self.height,
            scheme: self.scheme.clone(),
            budget_kind: self.budget_kind.clone(),
            budget_bits: self.budget.to_bits(),
            seed: self.seed,
            max_depth: self.max_depth,
            roulette_depth: self.roulette_depth,
            sampler: self.sampler.clone(),
        }
    }

    pub fn group(&self) -> GroupKey {
        GroupKey {
            scene: self.scene.clone(),
            scene_hash: self.scene_hash.clone(),
            scheme: self.scheme.clone(),
            budget_kind: self.budget_kind.clone(),
            budget_bits: self.budget.to_bits(),
            max_depth: self.max_depth,
            roulette_depth: self.roulette_depth,
            sampler: self.sampler.clone(),
            width: self.width,
            height: self.height,
        }
    }

    /// The record as a JSON object without the timing fields (and without `experiment`, `cell`
    /// and `grdf_version`, which do not change the numbers): what must agree between two runs
    /// of the same cell.
    pub fn numbers(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).expect("a record serialises");
        if let Some(m) = v.as_object_mut() {
            for f in TIMING_FIELDS
                .iter()
                .chain(&["experiment", "cell", "grdf_version"])
            {
                m.remove(*f);
            }
        }
        v
    }

    /// Whether two records of one cell agree in every number but the timing ones. NaN equals
    /// NaN here (both are written as null).
    pub fn same_numbers(&self, other: &CellRecord) -> bool {
        self.numbers() == other.numbers()
    }

    /// One JSON line (no trailing newline).
    pub fn to_line(&self) -> String {
        serde_json::to_string(self).expect("a record serialises")
    }
}

/// Records read from a JSON-lines file.
#[derive(Debug, Default)]
pub struct ReadResults {
    pub records: Vec<CellRecord>,
    /// Bytes of an incomplete last line (no newline: the writer was killed mid-line), ignored.
    pub truncated_bytes: usize,
    /// Length of the complete part of the file.
    pub complete_len: u64,
}

/// Reads a results file. Every complete line (ending in a newline) must be a record; an
/// incomplete last line, which only a killed writer leaves, is reported in `truncated_bytes`
/// and ignored. A missing file reads as empty when `missing_ok`.
pub fn read_results(path: &Path, missing_ok: bool) -> Result<ReadResults, String> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if missing_ok && e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(ReadResults::default());
        }
        Err(e) => return Err(format!("cannot read {}: {e}", path.display())),
    };
    let complete_len = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut out = ReadResults {
        records: Vec::new(),
        truncated_bytes: bytes.len() - complete_len,
        complete_len: complete_len as u64,
    };
    for (i, line) in bytes[..complete_len].split(|&b| b == b'\n').enumerate() {
        let text = std::str::from_utf8(line)
            .map_err(|_| format!("{}:{}: not UTF-8 text", path.display(), i + 1))?;
        if text.trim().is_empty() {
            continue;
        }
        let r: CellRecord = serde_json::from_str(text).map_err(|e| {
            format!(
                "{}:{}: not a grdf result record: {e}",
                path.display(),
                i + 1
            )
        })?;
        out.records.push(r);
    }
    Ok(out)
}

/// Appends whole records to a JSON-lines file: each line is written with one `write_all`
/// (line and newline together) and synced to disk, so a kill leaves at most one incomplete
/// last line, which [`read_results`] ignores and [`ResultsWriter::open`] cuts off.
pub struct ResultsWriter {
    file: File,
    pub path: PathBuf,
}

impl ResultsWriter {
    /// Opens `path` for appending (creating it and its directory), first cutting off an
    /// incomplete last line left by a killed writer. Returns the writer and the records
    /// already in the file.
    pub fn open(path: &Path) -> Result<(ResultsWriter, ReadResults), String> {
        crate::inputs::check_output(path)?;
        if let Some(dir) = path.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create directory {}: {e}", dir.display()))?;
        }
        let existing = read_results(path, true)?;
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| format!("cannot open {} for appending: {e}", path.display()))?;
        if existing.truncated_bytes > 0 {
            eprintln!(
                "{}: ignoring an incomplete last line ({} bytes) left by an interrupted run",
                path.display(),
                existing.truncated_bytes
            );
            file.set_len(existing.complete_len).map_err(|e| {
                format!(
                    "cannot cut the incomplete last line of {}: {e}",
                    path.display()
                )
            })?;
        }
        Ok((
            ResultsWriter {
                file,
                path: path.to_path_buf(),
            },
            existing,
        ))
    }

    pub fn append(&mut self, r: &CellRecord) -> Result<(), String> {
        let mut line = r.to_line();
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .and_then(|_| self.file.sync_data())
            .map_err(|e| format!("cannot append to {}: {e}", self.path.display()))
    }
}

/// Writes records as a JSON-lines file atomically.
pub fn write_results(path: &Path, records: &[CellRecord]) -> Result<(), String> {
    crate::atomic::write_atomic(path, |w| -> std::io::Result<()> {
        for r in records {
            w.write_all(r.to_line().as_bytes())?;
            w.write_all(b"\n")?;
        }
        Ok(())
    })
}

/// Mean and 95% Student-t confidence interval over seeds (lo/hi are null with one seed).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub mean: Option<f64>,
    pub lo: Option<f64>,
    pub hi: Option<f64>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Mean and CI of the finite values of `xs` (non-finite ones are left out).
pub fn summarize(xs: &[f64]) -> Summary {
    let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    let mean = finite(stats::mean(&v));
    match stats::confidence_interval(&v) {
        Ok(ci) => Summary {
            mean,
            lo: finite(ci.lo),
            hi: finite(ci.hi),
        },
        Err(_) => Summary {
            mean,
            lo: None,
            hi: None,
        },
    }
}

/// The aggregate over seeds of one (scene, scheme, budget, max_depth, roulette_depth, sampler)
/// group: for each quantity `Q`, `Q_mean`, `Q_lo`, `Q_hi` (95% Student-t interval over seeds,
/// n−1 degrees of freedom; null with fewer than two seeds or non-finite values).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AggregateRecord {
    pub experiment: String,
    pub scene: String,
    pub scene_name: String,
    pub scene_hash: String,
    pub width: u32,
    pub height: u32,
    pub scheme: String,
    pub scheme_family: String,
    pub params: BTreeMap<String, serde_json::Value>,
    pub budget_kind: String,
    pub budget: f64,
    pub max_depth: i32,
    #[serde(default = "first_bounce")]
    pub roulette_depth: u32,
    pub sampler: String,
    /// Number of seeds (cells) aggregated.
    pub n: usize,
    pub seeds: Vec<u64>,
    /// Confidence level of the intervals (0.95).
    pub level: f64,
    pub rel_mse_mean: Option<f64>,
    pub rel_mse_lo: Option<f64>,
    pub rel_mse_hi: Option<f64>,
    /// Trimmed relMSE, HDR-ꟻLIP and SSIM over seeds (absent, or null, in aggregates of
    /// records without them).
    #[serde(default)]
    pub rel_mse_trimmed_mean: Option<f64>,
    #[serde(default)]
    pub rel_mse_trimmed_lo: Option<f64>,
    #[serde(default)]
    pub rel_mse_trimmed_hi: Option<f64>,
    #[serde(default)]
    pub flip_mean: Option<f64>,
    #[serde(default)]
    pub flip_lo: Option<f64>,
    #[serde(default)]
    pub flip_hi: Option<f64>,
    #[serde(default)]
    pub ssim_mean: Option<f64>,
    #[serde(default)]
    pub ssim_lo: Option<f64>,
    #[serde(default)]
    pub ssim_hi: Option<f64>,
    pub mse_mean: Option<f64>,
    pub mse_lo: Option<f64>,
    pub mse_hi: Option<f64>,
    pub bias_r_mean: Option<f64>,
    pub bias_r_lo: Option<f64>,
    pub bias_r_hi: Option<f64>,
    pub bias_g_mean: Option<f64>,
    pub bias_g_lo: Option<f64>,
    pub bias_g_hi: Option<f64>,
    pub bias_b_mean: Option<f64>,
    pub bias_b_lo: Option<f64>,
    pub bias_b_hi: Option<f64>,
    pub spp_mean: Option<f64>,
    pub spp_lo: Option<f64>,
    pub spp_hi: Option<f64>,
    pub rays_mean: Option<f64>,
    pub rays_lo: Option<f64>,
    pub rays_hi: Option<f64>,
    pub wall_seconds_mean: Option<f64>,
    pub wall_seconds_lo: Option<f64>,
    pub wall_seconds_hi: Option<f64>,
    pub cpu_seconds_mean: Option<f64>,
    pub cpu_seconds_lo: Option<f64>,
    pub cpu_seconds_hi: Option<f64>,
    /// Mean over seeds of the per-cell `1/(rel_mse · rays)`.
    pub efficiency_rays_mean: Option<f64>,
    pub efficiency_rays_lo: Option<f64>,
    pub efficiency_rays_hi: Option<f64>,
    pub efficiency_seconds_mean: Option<f64>,
    pub efficiency_seconds_lo: Option<f64>,
    pub efficiency_seconds_hi: Option<f64>,
    /// Sums over seeds of the estimates lost.
    #[serde(default)]
    pub lost_nonfinite: u64,
    #[serde(default)]
    pub lost_weightless: u64,
    #[serde(default)]
    pub lost_overflow: u64,
    /// Sum over seeds of the non-finite pixels left out of the metrics.
    pub nonfinite_pixels: u64,
}

/// Aggregates records over seeds, one [`AggregateRecord`] per group, sorted by scene, scheme,
/// budget kind and budget. A cell present twice counts once (the first record).
pub fn aggregate(records: &[CellRecord]) -> Vec<AggregateRecord> {
    let mut groups: BTreeMap<GroupKey, Vec<&CellRecord>> = BTreeMap::new();
    let mut seen = std::collections::HashSet::new();
    for r in records {
        if seen.insert(r.key()) {
            groups.entry(r.group()).or_default().push(r);
        }
    }
    let mut out: Vec<AggregateRecord> = groups
        .into_values()
        .map(|mut rs| {
            rs.sort_by_key(|r| r.seed);
            let first = rs[0];
            let col = |f: &dyn Fn(&CellRecord) -> f64| {
                summarize(&rs.iter().map(|r| f(r)).collect::<Vec<_>>())
            };
            let rel = col(&|r| r.rel_mse);
            let trimmed = col(&|r| r.rel_mse_trimmed);
            let flip = col(&|r| r.flip);
            let ssim = col(&|r| r.ssim);
            let mse = col(&|r| r.mse);
            let br = col(&|r| r.bias_r);
            let bg = col(&|r| r.bias_g);
            let bb = col(&|r| r.bias_b);
            let spp = col(&|r| r.spp as f64);
            let rays = col(&|r| r.rays as f64);
            let wall = col(&|r| r.wall_seconds);
            let cpu = col(&|r| r.cpu_seconds);
            let er = col(&|r| r.efficiency_rays);
            let es = col(&|r| r.efficiency_seconds);
            AggregateRecord {
                experiment: first.experiment.clone(),
                scene: first.scene.clone(),
                scene_name: first.scene_name.clone(),
                scene_hash: first.scene_hash.clone(),
                width: first.width,
                height: first.height,
                scheme: first.scheme.clone(),
                scheme_family: first.scheme_family.clone(),
                params: first.params.clone(),
                budget_kind: first.budget_kind.clone(),
                budget: first.budget,
                max_depth: first.max_depth,
                roulette_depth: first.roulette_depth,
                sampler: first.sampler.clone(),
                n: rs.len(),
                seeds: rs.iter().map(|r| r.seed).collect(),
                level: stats::DEFAULT_LEVEL,
                rel_mse_mean: rel.mean,
                rel_mse_lo: rel.lo,
                rel_mse_hi: rel.hi,
                rel_mse_trimmed_mean: trimmed.mean,
                rel_mse_trimmed_lo: trimmed.lo,
                rel_mse_trimmed_hi: trimmed.hi,
                flip_mean: flip.mean,
                flip_lo: flip.lo,
                flip_hi: flip.hi,
                ssim_mean: ssim.mean,
                ssim_lo: ssim.lo,
                ssim_hi: ssim.hi,
                mse_mean: mse.mean,
                mse_lo: mse.lo,
                mse_hi: mse.hi,
                bias_r_mean: br.mean,
                bias_r_lo: br.lo,
                bias_r_hi: br.hi,
                bias_g_mean: bg.mean,
                bias_g_lo: bg.lo,
                bias_g_hi: bg.hi,
                bias_b_mean: bb.mean,
                bias_b_lo: bb.lo,
                bias_b_hi: bb.hi,
                spp_mean: spp.mean,
                spp_lo: spp.lo,
                spp_hi: spp.hi,
                rays_mean: rays.mean,
                rays_lo: rays.lo,
                rays_hi: rays.hi,
                wall_seconds_mean: wall.mean,
                wall_seconds_lo: wall.lo,
                wall_seconds_hi: wall.hi,
                cpu_seconds_mean: cpu.mean,
                cpu_seconds_lo: cpu.lo,
                cpu_seconds_hi: cpu.hi,
                efficiency_rays_mean: er.mean,
                efficiency_rays_lo: er.lo,
                efficiency_rays_hi: er.hi,
                efficiency_seconds_mean: es.mean,
                efficiency_seconds_lo: es.lo,
                efficiency_seconds_hi: es.hi,
                lost_nonfinite: rs.iter().map(|r| r.lost_nonfinite).sum(),
                lost_weightless: rs.iter().map(|r| r.lost_weightless).sum(),
                lost_overflow: rs.iter().map(|r| r.lost_overflow).sum(),
                nonfinite_pixels: rs.iter().map(|r| r.nonfinite_pixels).sum(),
            }
        })
        .collect();
    out.sort_by(|a, b| {
        fn key(a: &AggregateRecord) -> (&str, &str, &str, i32, u32, &str) {
            (
                &a.scene,
                &a.scheme,
                &a.budget_kind,
                a.max_depth,
                a.roulette_depth,
                &a.sampler,
            )
        }
        key(a).cmp(&key(b)).then(a.budget.total_cmp(&b.budget))
    });
    out
}

/// Writes the aggregate of `records` as JSON lines, atomically.
pub fn write_aggregate(path: &Path, records: &[CellRecord]) -> Result<usize, String> {
    let agg = aggregate(records);
    crate::atomic::write_atomic(path, |w| -> std::io::Result<()> {
        for a in &agg {
            w.write_all(serde_json::to_string(a).expect("serialises").as_bytes())?;
            w.write_all(b"\n")?;
        }
        Ok(())
    })?;
    Ok(agg.len())
}

/// Reads an aggregate JSON-lines file.
pub fn read_aggregate(path: &Path) -> Result<Vec<AggregateRecord>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l)
                .map_err(|e| format!("{}:{}: not an aggregate record: {e}", path.display(), i + 1))
        })
        .collect()
}

/// Where the aggregate of a results file goes: `aggregate.jsonl` beside `results.jsonl`, else
/// `STEM.aggregate.jsonl` beside `STEM.jsonl`.
pub fn aggregate_path(results: &Path) -> PathBuf {
    let stem = results
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if stem == "results" {
        results.with_file_name("aggregate.jsonl")
    } else {
        results.with_file_name(format!("{stem}.aggregate.jsonl"))
    }
}

/// Index of records by cell key (first occurrence).
pub fn by_key(records: &[CellRecord]) -> HashMap<CellKey, &CellRecord> {
    let mut m = HashMap::new();
    for r in records {
        m.entry(r.key()).or_insert(r);
    }
    m
}
