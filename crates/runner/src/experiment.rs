//! Experiment files (`experiments/*.json`): scenes × schemes (explicit strings or parameter
//! grids) × roulette depths × budgets × seeds, plus the path length, the sampler and what
//! images to keep. The format is documented with an example in `experiments/README.md`.
//!
//! Every mistake gives an error that names the file and the field (`schemes[2].grid.w`,
//! `budgets.rays[0]`, …). Cells are enumerated in a fixed order: scenes, then schemes, then
//! roulette depths, then seeds, then budgets (fastest); a *job* is one (scene, scheme,
//! roulette depth, seed) with all its budgets, rendered once and measured at each budget as
//! the render passes it.

use crate::render::Budget;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use transport::SamplerKind;

/// The file as written (before validation).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    /// Name of the experiment, recorded in every result (default: the file's stem).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Scene files, relative to the current directory.
    pub scenes: Vec<String>,
    /// Each entry: a scheme string (`"balance"`, `"extended-pt:w=0.5"`) or an object
    /// `{"name": "extended-pt", "params": {...}, "grid": {"w": [0, 0.5, 1]}}`.
    pub schemes: Vec<Value>,
    pub budgets: BudgetsFile,
    /// A count n (seeds 0..n) or a list of seeds.
    pub seeds: Value,
    /// Path segments from the camera, −1 unlimited (default −1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_depth: Option<i32>,
    /// Path segments before Russian roulette applies (default 1: from the first bounce, the
    /// paper's; 5 is Mitsuba's `rr_depth`), or a list of them: an axis of the sweep.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roulette_depth: Option<Value>,
    /// `independent` (default: every seed independent) or `sobol`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampler: Option<String>,
    /// Directory of the references (default `reference`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_dir: Option<String>,
    /// Which renders to keep as EXR: `none` (default), `first_seed` or `all`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub images: Option<Images>,
    /// What a cell measures: `image` (default: the camera's image against the reference image)
    /// or `flux` (every sensor's flux against `reference_dir/NAME.flux.json`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measure: Option<Measure>,
    /// Learning schemes' pilot: this share of each cell's budget (default: each scheme's own).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pilot: Option<f64>,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    #[default]
    Image,
    Flux,
}

#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BudgetsFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spp: Option<Vec<Value>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rays: Option<Vec<Value>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seconds: Option<Vec<Value>>,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Images {
    #[default]
    None,
    FirstSeed,
    All,
}

/// A scene of the experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneEntry {
    /// As written in the file.
    pub path: String,
    /// The file's stem: names the reference and the plots.
    pub name: String,
}

/// A scheme of the experiment (one point of a grid).
#[derive(Clone, Debug, PartialEq)]
pub struct SchemeEntry {
    /// Canonical name (`scheme.name()`), e.g. `extended-pt:w=0.5`.
    pub name: String,
    /// Without parameters, e.g. `extended-pt`.
    pub family: String,
    /// The canonical name's parameters.
    pub params: BTreeMap<String, Value>,
    /// Where it came from, e.g. `schemes[2] (extended-pt:w=0.5)`.
    pub origin: String,
}

/// A validated experiment.
pub struct Experiment {
    pub name: String,
    /// The file it was read from (or a description of a built-in one).
    pub source: String,
    pub file: ExperimentFile,
    pub scenes: Vec<SceneEntry>,
    pub loaded: Vec<scene::Scene>,
    pub schemes: Vec<SchemeEntry>,
    pub budgets: Vec<Budget>,
    pub seeds: Vec<u64>,
    pub max_depth: i32,
    /// The roulette depths swept (one, 1, unless the file lists several).
    pub roulette_depths: Vec<u32>,
    pub sampler: SamplerKind,
    pub reference_dir: PathBuf,
    pub images: Images,
    pub measure: Measure,
    /// Learning schemes' pilot share (None: each scheme's default).
    pub pilot: Option<f64>,
    /// The experiment file and the scenes' files, protected from being written while the
    /// experiment lives.
    pub inputs: Vec<crate::inputs::Protected>,
}

/// One cell: a render of one scene with one scheme to one budget with one seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    pub index: usize,
    pub job: usize,
    pub scene: usize,
    pub scheme: usize,
    pub roulette_depth: u32,
    pub seed: u64,
    pub budget: Budget,
}

/// One job: a (scene, scheme, roulette depth, seed) rendered once to its largest budget,
/// measured at each.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    pub index: usize,
    pub scene: usize,
    pub scheme: usize,
    pub roulette_depth: u32,
    pub seed: u64,
    pub cells: Vec<Cell>,
}

/// A roulette depth of the experiment file: a whole number of path segments in range.
fn roulette_depth_of(x: &Value) -> Result<u32, String> {
    let k = x
        .as_u64()
        .ok_or_else(|| format!("`{x}` is not a whole number of path segments"))?;
    let k = u32::try_from(k).unwrap_or(u32::MAX);
    crate::render::check_roulette_depth(k)?;
    Ok(k)
}

/// The parameters of a canonical scheme string, values as numbers or booleans where they read
/// as such.
pub fn scheme_params(canonical: &str) -> (String, BTreeMap<String, Value>) {
    let (family, rest) = match canonical.split_once(':') {
        Some((f, r)) => (f.to_string(), r),
        None => (canonical.to_string(), ""),
    };
    let mut params = BTreeMap::new();
    for kv in rest.split(',').filter(|s| !s.is_empty()) {
        if let Some((k, v)) = kv.split_once('=') {
            let value = if let Ok(x) = v.parse::<f64>() {
                serde_json::Number::from_f64(x)
                    .map(Value::Number)
                    .unwrap_or(Value::String(v.into()))
            } else if let Ok(b) = v.parse::<bool>() {
                Value::Bool(b)
            } else {
                Value::String(v.to_string())
            };
            params.insert(k.to_string(), value);
        }
    }
    (family, params)
}

fn param_text(v: &Value) -> Option<String> {
    match v {
        Value::Number(n) => n.as_f64().map(transport::schemes::fmt_param),
        Value::Bool(b) => Some(b.to_string()),
        Value::String(s) => Some(s.clone()),
        _ => None,
    }
}

/// A name that becomes a file or folder name (`results/NAME`, `reference/NAME.exr`): letters,
/// digits, `.`, `_` and `-`, not starting with `.`, at most 100 characters, so it cannot leave
/// its folder or hide.
pub fn check_safe_name(name: &str) -> Result<(), String> {
    let ok = !name.is_empty()
        && name.len() <= 100
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'));
    if ok {
        Ok(())
    } else {
        Err(format!(
            "`{name}` is not a safe name: use 1 to 100 letters, digits, `.`, `_` or `-`, not starting with `.` (it names files and folders)"
        ))
    }
}

fn budget_kind(b: &Budget) -> (&'static str, f64) {
    match *b {
        Budget::Spp(n) => ("spp", n as f64),
        Budget::Rays(n) => ("rays", n as f64),
        Budget::Seconds(s) => ("seconds", s),
    }
}

/// `spp`, `rays` or `seconds`, and the amount.
pub fn budget_parts(b: &Budget) -> (&'static str, f64) {
    budget_kind(b)
}

impl Experiment {
    /// Reads and validates an experiment file (scenes are loaded, so missing or broken scene
    /// files are reported here).
    pub fn load(path: &Path) -> Result<Experiment, String> {
        let guard = crate::inputs::protect([path]);
        let text = scene::read_bounded(path, 64 << 20, "experiment file")
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let default_name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut e = Experiment::from_json(&text, &path.display().to_string(), &default_name)?;
        e.inputs.push(guard);
        Ok(e)
    }

    /// Parses and validates experiment JSON; `source` names it in errors.
    pub fn from_json(text: &str, source: &str, default_name: &str) -> Result<Experiment, String> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let file: ExperimentFile = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
            let path = e.path().to_string();
            if path == "." {
                format!("{source}: {}", e.inner())
            } else {
                format!("{source}: {path}: {}", e.inner())
            }
        })?;
        // Nothing but white space may follow the experiment object.
        de.end()
            .map_err(|e| format!("{source}: after the experiment object: {e}"))?;
        Experiment::from_file(file, source, default_name)
    }

    /// Validates a parsed experiment file.
    pub fn from_file(
        file: ExperimentFile,
        source: &str,
        default_name: &str,
    ) -> Result<Experiment, String> {
        let err = |field: &str, msg: String| format!("{source}: {field}: {msg}");
        let name = file
            .name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        check_safe_name(&name).map_err(|e| err("name", e))?;

        // Scenes.
        if file.scenes.is_empty() {
            return Err(err("scenes", "the list of scenes is empty".into()));
        }
        let mut scenes = Vec::new();
        let mut loaded = Vec::new();
        let mut inputs = Vec::new();
        for (i, s) in file.scenes.iter().enumerate() {
            let field = format!("scenes[{i}]");
            if scenes.iter().any(|e: &SceneEntry| e.path == *s) {
                return Err(err(&field, format!("`{s}` is listed twice")));
            }
            let p = Path::new(s);
            let scene = scene::load(p).map_err(|e| err(&field, e.to_string()))?;
            inputs.push(crate::inputs::protect(&scene.files));
            crate::limits::check_render(&scene, &transport::RenderSettings::default())
                .map_err(|e| err(&field, e))?;
            let stem = p
                .file_stem()
                .map(|x| x.to_string_lossy().into_owned())
                .unwrap_or_default();
            if let Some(o) = scenes.iter().find(|e: &&SceneEntry| e.name == stem) {
                return Err(err(
                    &field,
                    format!(
                        "`{s}` has the same name `{stem}` as `{}` (references and plots are named by the file stem)",
                        o.path
                    ),
                ));
            }
            scenes.push(SceneEntry {
                path: s.clone(),
                name: stem,
            });
            loaded.push(scene);
        }

        // Schemes.
        if file.schemes.is_empty() {
            return Err(err("schemes", "the list of schemes is empty".into()));
        }
        let mut schemes: Vec<SchemeEntry> = Vec::new();
        let mut scheme_index: std::collections::HashMap<String, usize> = Default::default();
        for (i, entry) in file.schemes.iter().enumerate() {
            let field = format!("schemes[{i}]");
            let specs: Vec<(String, String)> = match entry {
                Value::String(s) => vec![(s.clone(), field.clone())],
                Value::Object(m) => {
                    for k in m.keys() {
                        if !["name", "params", "grid"].contains(&k.as_str()) {
                            return Err(err(
                                &field,
                                format!("unknown field `{k}`, expected `name`, `params` or `grid`"),
                            ));
                        }
                    }
                    let family = match m.get("name") {
                        Some(Value::String(s)) => s.clone(),
                        Some(_) => {
                            return Err(err(&format!("{field}.name"), "must be a string".into()));
                        }
                        None => return Err(err(&field, "missing field `name`".into())),
                    };
                    if family.contains(':') {
                        return Err(err(
                            &format!("{field}.name"),
                            format!(
                                "`{family}`: give parameters in `params` or `grid`, not in the name"
                            ),
                        ));
                    }
                    let mut fixed = Vec::new();
                    match m.get("params") {
                        None => {}
                        Some(Value::Object(p)) => {
                            for (k, v) in p {
                                let t = param_text(v).ok_or_else(|| {
                                    err(
                                        &format!("{field}.params.{k}"),
                                        "must be a number, boolean or string".into(),
                                    )
                                })?;
                                fixed.push(format!("{k}={t}"));
                            }
                        }
                        Some(_) => {
                            return Err(err(
                                &format!("{field}.params"),
                                "must be an object".into(),
                            ));
                        }
                    }
                    let mut axes: Vec<(String, Vec<String>)> = Vec::new();
                    match m.get("grid") {
                        None => {}
                        Some(Value::Object(g)) => {
                            if g.is_empty() {
                                return Err(err(
                                    &format!("{field}.grid"),
                                    "empty grid: give at least one parameter with a list of values"
                                        .into(),
                                ));
                            }
                            for (k, v) in g {
                                let f = format!("{field}.grid.{k}");
                                if m.get("params").and_then(|p| p.get(k)).is_some() {
                                    return Err(err(&f, format!("`{k}` is also in `params`")));
                                }
                                let Value::Array(vals) = v else {
                                    return Err(err(&f, "must be a list of values".into()));
                                };
                                if vals.is_empty() {
                                    return Err(err(
                                        &f,
                                        "empty grid: the list of values is empty".into(),
                                    ));
                                }
                                let mut texts = Vec::new();
                                for (j, x) in vals.iter().enumerate() {
                                    texts.push(param_text(x).ok_or_else(|| {
                                        err(
                                            &format!("{f}[{j}]"),
                                            "must be a number, boolean or string".into(),
                                        )
                                    })?);
                                }
                                axes.push((k.clone(), texts));
                            }
                        }
                        Some(_) => {
                            return Err(err(
                                &format!("{field}.grid"),
                                "must be an object of parameter lists".into(),
                            ));
                        }
                    }
                    // Every value of every axis is checked (parameter names and ranges) with
                    // the other axes at their first value, and the size of the grid is bounded,
                    // before the grid is expanded.
                    let first: Vec<String> =
                        axes.iter().map(|(k, v)| format!("{k}={}", v[0])).collect();
                    for (a, (k, vals)) in axes.iter().enumerate() {
                        for (j, v) in vals.iter().enumerate() {
                            let mut c = fixed.clone();
                            for (b, f) in first.iter().enumerate() {
                                c.push(if a == b {
                                    format!("{k}={v}")
                                } else {
                                    f.clone()
                                });
                            }
                            transport::parse_scheme(&format!("{family}:{}", c.join(",")))
                                .map_err(|e| err(&format!("{field}.grid.{k}[{j}]"), e))?;
                        }
                    }
                    let size = axes
                        .iter()
                        .try_fold(1usize, |n, (_, v)| n.checked_mul(v.len()))
                        .filter(|&n| n + schemes.len() <= crate::limits::max_cells());
                    if size.is_none() {
                        return Err(err(
                            &format!("{field}.grid"),
                            format!(
                                "the schemes so far and this grid have more than {} points (the cell limit; raise it with `grdf --max-cells N`)",
                                crate::limits::max_cells()
                            ),
                        ));
                    }
                    // Cartesian product of the grid axes (keys in sorted order, values as listed).
                    let mut combos: Vec<Vec<String>> = vec![fixed.clone()];
                    for (k, vals) in &axes {
                        combos = combos
                            .into_iter()
                            .flat_map(|c| {
                                vals.iter().map(move |v| {
                                    let mut c = c.clone();
                                    c.push(format!("{k}={v}"));
                                    c
                                })
                            })
                            .collect();
                    }
                    combos
                        .into_iter()
                        .map(|c| {
                            let spec = if c.is_empty() {
                                family.clone()
                            } else {
                                format!("{family}:{}", c.join(","))
                            };
                            let origin = if axes.is_empty() {
                                field.clone()
                            } else {
                                format!("{field}.grid")
                            };
                            (spec, origin)
                        })
                        .collect()
                }
                _ => {
                    return Err(err(
                        &field,
                        "must be a scheme string or an object with `name`".into(),
                    ));
                }
            };
            for (spec, origin) in specs {
                let scheme = transport::parse_scheme(&spec).map_err(|e| err(&origin, e))?;
                let canonical = scheme.name();
                if let Some(o) = scheme_index.get(&canonical).map(|&i| &schemes[i]) {
                    return Err(err(
                        &origin,
                        format!(
                            "`{spec}` is the same scheme as `{}` from {}",
                            o.name, o.origin
                        ),
                    ));
                }
                let (family, params) = scheme_params(&canonical);
                scheme_index.insert(canonical.clone(), schemes.len());
                schemes.push(SchemeEntry {
                    name: canonical,
                    family,
                    params,
                    origin: format!("{origin} ({spec})"),
                });
            }
        }

        // Budgets.
        let mut budgets = Vec::new();
        let mut seen_budgets = std::collections::HashSet::new();
        let b = &file.budgets;
        if b.spp.is_none() && b.rays.is_none() && b.seconds.is_none() {
            return Err(err(
                "budgets",
                "give at least one of `spp`, `rays` or `seconds` with a list of budgets".into(),
            ));
        }
        for (kind, list) in [("spp", &b.spp), ("rays", &b.rays), ("seconds", &b.seconds)] {
            let Some(list) = list else { continue };
            let field = format!("budgets.{kind}");
            if list.is_empty() {
                return Err(err(&field, "the list of budgets is empty".into()));
            }
            if list.len() > crate::limits::max_cells() {
                return Err(err(
                    &field,
                    format!(
                        "{} budgets are more than the cell limit {} (raise it with `grdf --max-cells N`)",
                        list.len(),
                        crate::limits::max_cells()
                    ),
                ));
            }
            for (j, v) in list.iter().enumerate() {
                let f = format!("{field}[{j}]");
                let x = v
                    .as_f64()
                    .ok_or_else(|| err(&f, format!("`{v}` is not a number")))?;
                let budget = match kind {
                    "spp" => {
                        if !(x >= 1.0 && x.fract() == 0.0 && x <= u32::MAX as f64) {
                            return Err(err(
                                &f,
                                format!("{x} is not a whole number of samples per pixel ≥ 1"),
                            ));
                        }
                        Budget::Spp(x as u32)
                    }
                    "rays" => {
                        if !(x >= 1.0 && x.is_finite() && x < 1.8e19) {
                            return Err(err(&f, format!("{x} is not a positive number of rays")));
                        }
                        Budget::Rays(x.round() as u64)
                    }
                    _ => {
                        if !(x > 0.0 && x.is_finite()) {
                            return Err(err(
                                &f,
                                format!("{x} is not a positive number of seconds"),
                            ));
                        }
                        Budget::Seconds(x)
                    }
                };
                budget.validate().map_err(|e| err(&f, e))?;
                let (k, amount) = budget_kind(&budget);
                if !seen_budgets.insert((k, amount.to_bits())) {
                    return Err(err(
                        &f,
                        format!("budget {} is listed twice", budget.describe()),
                    ));
                }
                budgets.push(budget);
            }
        }

        // Seeds.
        let seeds: Vec<u64> = match &file.seeds {
            Value::Number(n) => {
                let c = n.as_u64().filter(|&c| c >= 1).ok_or_else(|| {
                    err("seeds", format!("`{n}` is not a positive whole number of seeds (or give a list of seeds)"))
                })?;
                if c > 100_000 {
                    return Err(err("seeds", format!("{c} seeds is more than 100000")));
                }
                (0..c).collect()
            }
            Value::Array(a) => {
                if a.is_empty() {
                    return Err(err("seeds", "the list of seeds is empty".into()));
                }
                if a.len() > 100_000 {
                    return Err(err(
                        "seeds",
                        format!("{} seeds is more than 100000", a.len()),
                    ));
                }
                let mut v = Vec::new();
                let mut seen = std::collections::HashSet::new();
                for (j, s) in a.iter().enumerate() {
                    let x = s.as_u64().ok_or_else(|| {
                        err(
                            &format!("seeds[{j}]"),
                            format!("`{s}` is not a non-negative whole number"),
                        )
                    })?;
                    if !seen.insert(x) {
                        return Err(err(
                            &format!("seeds[{j}]"),
                            format!("seed {x} is listed twice"),
                        ));
                    }
                    v.push(x);
                }
                v
            }
            other => {
                return Err(err(
                    "seeds",
                    format!("`{other}` is neither a count nor a list of seeds"),
                ));
            }
        };

        let roulette_depths = match &file.roulette_depth {
            None => vec![1],
            Some(Value::Array(list)) if list.is_empty() => {
                return Err(err("roulette_depth", "an empty list".to_string()));
            }
            Some(Value::Array(list)) => {
                let mut v = Vec::new();
                for (i, x) in list.iter().enumerate() {
                    let field = format!("roulette_depth[{i}]");
                    let k = roulette_depth_of(x).map_err(|e| err(&field, e))?;
                    if v.contains(&k) {
                        return Err(err(&field, format!("{k} is listed twice")));
                    }
                    v.push(k);
                }
                v
            }
            Some(x) => vec![roulette_depth_of(x).map_err(|e| err("roulette_depth", e))?],
        };
        let cells = [
            scenes.len(),
            schemes.len(),
            roulette_depths.len(),
            seeds.len(),
            budgets.len(),
        ]
        .iter()
        .try_fold(1usize, |n, &k| n.checked_mul(k))
        .filter(|&n| n <= crate::limits::max_cells());
        if cells.is_none() {
            return Err(err(
                "schemes",
                format!(
                    "{} scenes × {} schemes × {} roulette depths × {} seeds × {} budgets is more than {} cells (the cell limit; raise it with `grdf --max-cells N`)",
                    scenes.len(),
                    schemes.len(),
                    roulette_depths.len(),
                    seeds.len(),
                    budgets.len(),
                    crate::limits::max_cells()
                ),
            ));
        }
        let max_depth = file.max_depth.unwrap_or(-1);
        crate::render::check_max_depth(max_depth).map_err(|e| err("max_depth", e))?;
        let sampler: SamplerKind = match &file.sampler {
            None => SamplerKind::Independent,
            Some(s) => s.parse().map_err(|e| err("sampler", e))?,
        };
        if sampler == SamplerKind::ZSobol
            && let Some(b) = budgets.iter().find(|b| !matches!(b, Budget::Spp(_)))
        {
            return Err(err(
                "sampler",
                format!(
                    "zsobol lays out each pixel's samples for a known count: it needs spp budgets, not {}",
                    b.describe()
                ),
            ));
        }
        let reference_dir = PathBuf::from(
            file.reference_dir
                .clone()
                .unwrap_or_else(|| "reference".into()),
        );
        let images = file.images.unwrap_or_default();
        let measure = file.measure.unwrap_or_default();
        if measure == Measure::Flux && sampler == SamplerKind::ZSobol {
            return Err(err("sampler", crate::flux::ZSOBOL_REFUSED.to_string()));
        }
        let pilot = file.pilot;
        if let Some(p) = pilot
            && !(0.0..1.0).contains(&p)
        {
            return Err(err(
                "pilot",
                format!("{p} is not a share of the budget in [0, 1)"),
            ));
        }
        if measure == Measure::Flux
            && let Some(i) = loaded.iter().position(|s| s.sensors.is_empty())
        {
            return Err(err(
                &format!("scenes[{i}]"),
                format!(
                    "`{}` has no sensor (`\"sensor\": true`), but the experiment measures flux",
                    scenes[i].path
                ),
            ));
        }
        Ok(Experiment {
            name,
            source: source.to_string(),
            file,
            scenes,
            loaded,
            schemes,
            budgets,
            seeds,
            max_depth,
            roulette_depths,
            sampler,
            reference_dir,
            images,
            measure,
            pilot,
            inputs,
        })
    }

    /// Every job in the fixed order (scenes, schemes, roulette depths, seeds), each with its
    /// cells (budgets in the order of the file: spp, then rays, then seconds).
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        let nb = self.budgets.len();
        for scene in 0..self.scenes.len() {
            for scheme in 0..self.schemes.len() {
                for &roulette_depth in &self.roulette_depths {
                    for &seed in &self.seeds {
                        let job = jobs.len();
                        let cells = self
                            .budgets
                            .iter()
                            .enumerate()
                            .map(|(b, &budget)| Cell {
                                index: job * nb + b,
                                job,
                                scene,
                                scheme,
                                roulette_depth,
                                seed,
                                budget,
                            })
                            .collect();
                        jobs.push(Job {
                            index: job,
                            scene,
                            scheme,
                            roulette_depth,
                            seed,
                            cells,
                        });
                    }
                }
            }
        }
        jobs
    }

    /// Number of cells.
    pub fn cell_count(&self) -> usize {
        self.scenes.len()
            * self.schemes.len()
            * self.roulette_depths.len()
            * self.seeds.len()
            * self.budgets.len()
    }

    /// The cell key a cell's record will have.
    pub fn cell_key(&self, c: &Cell) -> crate::results::CellKey {
        let scene = &self.loaded[c.scene];
        let (kind, amount) = budget_kind(&c.budget);
        // The size of what is measured: the image, or one value per sensor.
        let (width, height) = match self.measure {
            Measure::Image => (scene.camera.width, scene.camera.height),
            Measure::Flux => (scene.sensors.len() as u32, 1),
        };
        crate::results::CellKey {
            scene: self.scenes[c.scene].path.clone(),
            scene_hash: scene.hash.clone(),
            width,
            height,
            scheme: self.schemes[c.scheme].name.clone(),
            budget_kind: kind.to_string(),
            budget_bits: amount.to_bits(),
            seed: c.seed,
            max_depth: self.max_depth,
            roulette_depth: c.roulette_depth,
            sampler: self.sampler.to_string(),
        }
    }

    /// The render settings of `job` (its seed; Russian roulette on from its roulette depth; no
    /// strategy images; planned for the largest of its cells' spp budgets, which the `zsobol`
    /// sampler lays out its sequence for).
    pub fn settings(&self, job: &Job) -> transport::RenderSettings {
        transport::RenderSettings {
            seed: job.seed,
            max_depth: self.max_depth,
            sampler: self.sampler,
            russian_roulette: true,
            roulette_depth: job.roulette_depth,
            strategy_images: None,
            planned_spp: job
                .cells
                .iter()
                .filter_map(|c| match c.budget {
                    Budget::Spp(n) => Some(n),
                    _ => None,
                })
                .max(),
        }
    }

    /// Multiplies every budget by `factor` (spp and rays rounded, at least 1).
    pub fn scale_budgets(&mut self, factor: f64) -> Result<(), String> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(format!("budget factor {factor} is not a positive number"));
        }
        for b in &mut self.budgets {
            *b = match *b {
                Budget::Spp(n) => Budget::Spp(((n as f64 * factor).round() as u32).max(1)),
                Budget::Rays(n) => Budget::Rays(((n as f64 * factor).round() as u64).max(1)),
                Budget::Seconds(s) => Budget::Seconds(s * factor),
            };
        }
        let mut seen = Vec::new();
        for b in &self.budgets {
            if seen.contains(b) {
                return Err(format!(
                    "budget factor {factor} makes two budgets equal ({})",
                    b.describe()
                ));
            }
            seen.push(*b);
        }
        Ok(())
    }
}

/// Parses `K/N` (1 ≤ K ≤ N).
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard `{s}`: expected K/N with 1 ≤ K ≤ N, e.g. 3/8");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k: usize = k.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if n == 0 || k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}
