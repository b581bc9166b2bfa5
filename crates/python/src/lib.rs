//! `grdf._grdf`, the native half of the Python package `grdf` (the Python half, in
//! `python/grdf/`, turns paths and arguments into what this module takes and pandas into the
//! picture). Rendering releases the GIL; a per-pass hook takes it back to look for Ctrl-C and for
//! an exception raised by a Python weight scheme, and either stops the render cleanly. Every
//! library error comes back as a Python exception with the library's message (naming the file
//! and the field): `FileNotFoundError` where the named input file does not exist, else
//! `grdf.GrdfError` (a `ValueError`). Calls into `runner` go through the private module
//! `library` (`src/library.rs`) only.

mod library;
mod scheme;

use library::{Budget, Image};
use numpy::ndarray::Array3;
use numpy::{PyArray3, PyReadonlyArray3};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use scheme::PyScheme;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use transport::{Render, SamplerKind, WeightScheme};

pyo3::create_exception!(
    _grdf,
    GrdfError,
    PyValueError,
    "Bad input to grdf (a malformed or inconsistent scene, experiment or results file, an \
     unknown scheme, an out-of-range parameter). The message names the file and the field."
);

/// A library error about the input file `path`: `FileNotFoundError` if that file does not
/// exist, else `GrdfError`; the message is the library's.
fn input_error(path: &Path, msg: impl Into<String>) -> PyErr {
    let msg = msg.into();
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
        _ => GrdfError::new_err(msg),
    }
}

fn grdf_error(msg: impl Into<String>) -> PyErr {
    GrdfError::new_err(msg.into())
}

fn load_scene_file(path: &str) -> PyResult<scene::Scene> {
    let p = Path::new(path);
    scene::load(p).map_err(|e| input_error(p, e.to_string()))
}

/// A weight scheme given as a name (`"balance"`, `"power:beta=3"`) or as a Python object.
enum AnyScheme {
    Rust(Box<dyn WeightScheme>),
    Python(PyScheme),
}

impl AnyScheme {
    fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<AnyScheme> {
        if let Ok(s) = obj.cast::<PyString>() {
            let spec = s.to_str()?;
            transport::parse_scheme(spec)
                .map(AnyScheme::Rust)
                .map_err(grdf_error)
        } else {
            PyScheme::new(obj).map(AnyScheme::Python)
        }
    }

    fn get(&self) -> &dyn WeightScheme {
        match self {
            AnyScheme::Rust(s) => s.as_ref(),
            AnyScheme::Python(s) => s,
        }
    }

    fn python(&self) -> Option<&PyScheme> {
        match self {
            AnyScheme::Python(s) => Some(s),
            AnyScheme::Rust(_) => None,
        }
    }

    /// The error a Python scheme raised, if any.
    fn take_error(&self) -> Option<PyErr> {
        self.python().and_then(PyScheme::take_error)
    }
}

fn to_array<'py>(py: Python<'py>, img: &Image) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let flat: Vec<f32> = img.pixels.iter().flat_map(|p| p.to_array()).collect();
    let arr = Array3::from_shape_vec((img.height as usize, img.width as usize, 3), flat)
        .map_err(|e| grdf_error(format!("image of {}x{}: {e}", img.width, img.height)))?;
    Ok(PyArray3::from_owned_array(py, arr))
}

fn from_array(what: &str, arr: &PyReadonlyArray3<'_, f32>) -> PyResult<Image> {
    let a = arr.as_array();
    let (h, w, c) = a.dim();
    if c != 3 || h == 0 || w == 0 {
        return Err(PyValueError::new_err(format!(
            "{what}: expected an array of shape (height, width, 3) with height, width ≥ 1, got \
             ({h}, {w}, {c})"
        )));
    }
    let (Ok(width), Ok(height)) = (u32::try_from(w), u32::try_from(h)) else {
        return Err(PyValueError::new_err(format!(
            "{what}: {h}x{w} is too large"
        )));
    };
    let mut pixels = Vec::with_capacity(h * w);
    for y in 0..h {
        for x in 0..w {
            pixels.push(glam::Vec3::new(a[[y, x, 0]], a[[y, x, 1]], a[[y, x, 2]]));
        }
    }
    Ok(Image {
        width,
        height,
        pixels,
    })
}

fn budget_of(spp: Option<u32>, rays: Option<u64>, seconds: Option<f64>) -> PyResult<Budget> {
    let budget = match (spp, rays, seconds) {
        (Some(n), None, None) => Budget::Spp(n),
        (None, Some(n), None) => Budget::Rays(n),
        (None, None, Some(s)) => Budget::Seconds(s),
        (None, None, None) => Budget::Spp(16),
        _ => {
            return Err(PyValueError::new_err(
                "give one budget: spp, rays or seconds",
            ));
        }
    };
    if spp == Some(0) {
        return Err(PyValueError::new_err(
            "spp=0: at least one sample per pixel is needed",
        ));
    }
    budget.validate().map_err(PyValueError::new_err)?;
    Ok(budget)
}

/// Renders a scene; see `grdf.render` (python/grdf/__init__.py) for the arguments.
#[pyfunction]
#[pyo3(signature = (scene, spp, rays, seconds, scheme, seed, threads, max_depth, sampler,
    roulette, roulette_depth, pilot, info, strategies, strategy_depth, progress))]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    scene: &str,
    spp: Option<u32>,
    rays: Option<u64>,
    seconds: Option<f64>,
    scheme: &Bound<'py, PyAny>,
    seed: u64,
    threads: usize,
    max_depth: i32,
    sampler: &str,
    roulette: bool,
    roulette_depth: Option<u32>,
    pilot: Option<f64>,
    info: bool,
    strategies: bool,
    strategy_depth: usize,
    progress: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let budget = budget_of(spp, rays, seconds)?;
    let sampler: SamplerKind = sampler
        .parse()
        .map_err(|e: String| PyValueError::new_err(format!("sampler: {e}")))?;
    let scene_path = scene;
    let scene = load_scene_file(scene_path)?;
    let scheme = AnyScheme::from_py(scheme)?;
    // Python runs one thread at a time: with more than one worker, they only take the GIL in
    // turns and the render gets slower (about half the speed with two), so a Python scheme
    // renders on one worker unless told otherwise. The image does not depend on it.
    let threads = if threads == 0 && scheme.python().is_some() {
        1
    } else {
        threads
    };
    let opts = library::RenderOptions {
        seed,
        threads,
        max_depth,
        russian_roulette: roulette,
        roulette_depth,
        sampler,
        strategy_depth: strategies.then_some(strategy_depth),
        pilot,
    };
    let settings = library::settings(&opts).map_err(PyValueError::new_err)?;
    let mut signal: Option<PyErr> = None;
    let rendered = {
        let (scene, scheme, settings, signal) = (&scene, &scheme, &settings, &mut signal);
        py.detach(move || {
            let mut hook = |_: &Render<'_>, _: &library::Spent| {
                if scheme.python().is_some_and(PyScheme::failed) {
                    return Ok(ControlFlow::Break(()));
                }
                Ok(match Python::attach(|py| py.check_signals()) {
                    Ok(()) => ControlFlow::Continue(()),
                    Err(e) => {
                        *signal = Some(e);
                        ControlFlow::Break(())
                    }
                })
            };
            library::render_hooked(
                scene,
                scheme.get(),
                settings.clone(),
                budget,
                pilot,
                threads,
                progress.then_some("render"),
                &mut hook,
            )
        })
    };
    if let Some(e) = scheme.take_error() {
        return Err(e);
    }
    if let Some(e) = signal {
        return Err(e);
    }
    let r = rendered.map_err(grdf_error)?;
    let image = to_array(py, &r.image)?.into_any();
    if !info && !strategies {
        return Ok(image);
    }
    let mut out = vec![image];
    if info {
        let rec = library::sidecar(Path::new(scene_path), &scene, scheme.get(), &opts, &r);
        out.push(pythonize::pythonize(py, &rec)?);
    }
    if strategies {
        let (weighted, unweighted) = (PyDict::new(py), PyDict::new(py));
        if let Some(sf) = &r.strategies {
            for si in library::strategy_images(sf, r.passes) {
                let st = (si.strategy.s, si.strategy.t);
                weighted.set_item(st, to_array(py, &si.weighted)?)?;
                unweighted.set_item(st, to_array(py, &si.unweighted)?)?;
            }
        }
        out.push(weighted.into_any());
        out.push(unweighted.into_any());
    }
    Ok(PyTuple::new(py, out)?.into_any())
}

/// The parameters of registered scheme `name` (`transport::schemes::parameters`: what its
/// constructor reads) as `{key: default}`, and their ranges as `{key: [lo, hi]}` for numbers
/// and `{key: [False, True]}` for booleans.
fn scheme_params<'py>(
    py: Python<'py>,
    name: &str,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    use transport::schemes::ParamSpec;
    let (defaults, ranges) = (PyDict::new(py), PyDict::new(py));
    for p in transport::schemes::parameters(name).map_err(grdf_error)? {
        match p {
            ParamSpec::Number {
                key,
                default,
                lo,
                hi,
            } => {
                defaults.set_item(&key, default)?;
                ranges.set_item(&key, (lo, hi))?;
            }
            ParamSpec::Boolean { key, default } => {
                defaults.set_item(&key, default)?;
                ranges.set_item(&key, (false, true))?;
            }
        }
    }
    Ok((defaults, ranges))
}

fn strategy_kinds(set: transport::StrategySet) -> Vec<&'static str> {
    let flags = [
        set.emitter_hits,
        set.next_event,
        set.connections,
        set.light_tracing,
    ];
    scheme::STRATEGY_KINDS
        .iter()
        .zip(flags)
        .filter(|(_, f)| *f)
        .map(|(k, _)| *k)
        .collect()
}

/// The registered weight schemes: name, description, parameters with their defaults.
#[pyfunction]
fn schemes<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    let unbiased: Vec<&str> = transport::schemes::unbiased().collect();
    for (name, _, description) in transport::schemes::REGISTRY {
        let s = transport::parse_scheme(name).map_err(grdf_error)?;
        let canonical = s.name();
        let d = PyDict::new(py);
        d.set_item("name", *name)?;
        let (defaults, ranges) = scheme_params(py, name)?;
        d.set_item("parameters", defaults)?;
        d.set_item("ranges", ranges)?;
        d.set_item("description", *description)?;
        d.set_item("default", &canonical)?;
        d.set_item("strategies", strategy_kinds(s.strategies()))?;
        d.set_item("needs_pdfs", s.needs_pdfs())?;
        d.set_item("learning", s.learning().is_some())?;
        d.set_item("unbiased", unbiased.contains(name))?;
        list.append(d)?;
    }
    Ok(list)
}

/// Loads and validates a scene; returns its summary.
#[pyfunction]
fn load_scene<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyDict>> {
    let s = load_scene_file(path)?;
    let d = PyDict::new(py);
    d.set_item("path", path)?;
    d.set_item("hash", &s.hash)?;
    d.set_item("width", s.camera.width)?;
    d.set_item("height", s.camera.height)?;
    d.set_item(
        "files",
        s.files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("shapes", s.accel.shapes().len())?;
    d.set_item("materials", s.material_names.clone())?;
    let emitters = PyList::empty(py);
    for e in &s.lights.emitters {
        let ed = PyDict::new(py);
        ed.set_item("primitives", e.prims.len())?;
        ed.set_item("area", e.area)?;
        ed.set_item("power", e.power())?;
        emitters.append(ed)?;
    }
    d.set_item("emitters", emitters)?;
    let sensors = PyList::empty(py);
    for x in &s.sensors {
        let sd = PyDict::new(py);
        sd.set_item("name", &x.name)?;
        sd.set_item("primitives", x.prims.len())?;
        sd.set_item("area", x.area)?;
        sd.set_item("cone_deg", x.cone_deg)?;
        sensors.append(sd)?;
    }
    d.set_item("sensors", sensors)?;
    d.set_item("has_delta_material", s.has_delta_material)?;
    d.set_item("memory_bytes", s.memory_bytes())?;
    Ok(d)
}

/// Runs the weight audit (`transport::audit`) of a scheme on random paths of a scene.
#[pyfunction]
#[pyo3(signature = (scene, scheme, paths, seed, recorded))]
fn audit<'py>(
    py: Python<'py>,
    scene: &str,
    scheme: &Bound<'py, PyAny>,
    paths: usize,
    seed: u64,
    recorded: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if paths == 0 {
        return Err(PyValueError::new_err("paths=0: audit at least one path"));
    }
    let scene_path = scene;
    let scene = load_scene_file(scene_path)?;
    let scheme = AnyScheme::from_py(scheme)?;
    let result = {
        let (scene, scheme) = (&scene, &scheme);
        py.detach(move || {
            if recorded {
                transport::audit::audit_recorded(scene, scheme.get(), paths, seed)
            } else {
                transport::audit::audit(scene, scheme.get(), paths, seed)
            }
        })
    };
    if let Some(e) = scheme.take_error() {
        return Err(e);
    }
    let d = PyDict::new(py);
    d.set_item("scheme", scheme.get().name())?;
    d.set_item("scene", scene_path)?;
    d.set_item("seed", seed)?;
    d.set_item("recorded", recorded)?;
    match result {
        Ok(r) => {
            d.set_item("passed", true)?;
            d.set_item("paths", r.paths)?;
            d.set_item("worst", r.worst)?;
            d.set_item("error", py.None())?;
        }
        Err(e) => {
            d.set_item("passed", false)?;
            d.set_item("paths", paths)?;
            d.set_item("worst", py.None())?;
            d.set_item("error", e)?;
        }
    }
    Ok(d)
}

/// Reads an OpenEXR file into a float32 array (height, width, 3).
#[pyfunction]
fn read_exr<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let p = Path::new(path);
    let img = library::read_exr(p).map_err(|e| input_error(p, e))?;
    to_array(py, &img)
}

/// Writes a float32 array (height, width, 3) as OpenEXR (full floats, or half with half=True).
#[pyfunction]
fn write_exr(path: &str, image: PyReadonlyArray3<'_, f32>, half: bool) -> PyResult<()> {
    let img = from_array("image", &image)?;
    library::write_exr(&img, Path::new(path), half).map_err(grdf_error)
}

/// Every error metric of an image against a reference, as sweeps compute them.
#[pyfunction]
fn metrics<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
    reference: PyReadonlyArray3<'py, f32>,
) -> PyResult<Bound<'py, PyAny>> {
    let img = from_array("image", &image)?;
    let reference = from_array("reference", &reference)?;
    let m = py
        .detach(|| library::metrics(&img, &reference))
        .map_err(PyValueError::new_err)?;
    Ok(pythonize::pythonize(py, &m)?)
}

/// The pixel-by-pixel metrics (MSE, relMSE and its trimmed version with `eps`, bias) of an
/// image against a reference, as a dict.
#[pyfunction]
fn pointwise<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
    reference: PyReadonlyArray3<'py, f32>,
    eps: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let img = from_array("image", &image)?;
    let reference = from_array("reference", &reference)?;
    let p = py
        .detach(|| library::pointwise(&img, &reference, eps))
        .map_err(|e| PyValueError::new_err(e.replacen("eps ", "eps=", 1)))?;
    let d = PyDict::new(py);
    d.set_item("mse", p.mse)?;
    d.set_item("rel_mse", p.rel_mse)?;
    d.set_item("rel_mse_trimmed", p.rel_mse_trimmed)?;
    d.set_item("trimmed_pixels", p.trimmed_pixels)?;
    d.set_item("bias", p.bias.to_vec())?;
    d.set_item("nonfinite", p.nonfinite)?;
    d.set_item("pixels", p.pixels)?;
    Ok(d)
}

/// Pixels the trimmed relMSE leaves out of an image of `pixels` pixels.
#[pyfunction]
fn trimmed_count(pixels: u64) -> u64 {
    library::trimmed_count(pixels)
}

fn shard_of(shard: Option<&Bound<'_, PyAny>>) -> PyResult<Option<(usize, usize)>> {
    let Some(s) = shard.filter(|s| !s.is_none()) else {
        return Ok(None);
    };
    let text = if let Ok(s) = s.cast::<PyString>() {
        s.to_str()?.to_string()
    } else if let Ok((k, n)) = s.extract::<(i64, i64)>() {
        format!("{k}/{n}")
    } else {
        return Err(pyo3::exceptions::PyTypeError::new_err(
            "shard: expected \"K/N\" or a pair (K, N)",
        ));
    };
    library::parse_shard(&text)
        .map(Some)
        .map_err(|e| PyValueError::new_err(e.replacen("--shard ", "shard=", 1)))
}

/// Runs (or resumes) an experiment; returns what the sweep did.
#[pyfunction]
#[pyo3(signature = (experiment, out, shard, threads, reference_dir, show))]
fn sweep<'py>(
    py: Python<'py>,
    experiment: &str,
    out: Option<PathBuf>,
    shard: Option<&Bound<'py, PyAny>>,
    threads: usize,
    reference_dir: Option<PathBuf>,
    show: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let shard = shard_of(shard)?;
    let p = Path::new(experiment);
    let exp = library::load_experiment(p).map_err(|e| input_error(p, e))?;
    // Ctrl-C stops the sweep after the current pass (finished cells are kept) and raises
    // KeyboardInterrupt.
    let mut signal: Option<PyErr> = None;
    let s = py.detach(|| {
        let mut stop = || {
            if signal.is_none()
                && let Err(e) = Python::attach(|py| py.check_signals())
            {
                signal = Some(e);
            }
            signal.is_some()
        };
        library::sweep(&exp, out, shard, threads, reference_dir, show, &mut stop)
    });
    if let Some(e) = signal {
        return Err(e);
    }
    let s = s.map_err(grdf_error)?;
    let d = PyDict::new(py);
    d.set_item("experiment", &exp.name)?;
    d.set_item("results", s.results.display().to_string())?;
    d.set_item("aggregate", s.aggregate.display().to_string())?;
    d.set_item("cells", s.cells)?;
    d.set_item("skipped", s.skipped)?;
    d.set_item("ran", s.ran)?;
    d.set_item("interrupted", s.interrupted)?;
    d.set_item("wall_seconds", s.wall_seconds)?;
    Ok(d)
}

/// The records of a results file as dicts, and the bytes of an ignored incomplete last line.
#[pyfunction]
fn read_results<'py>(py: Python<'py>, path: &str) -> PyResult<(Bound<'py, PyList>, usize)> {
    let p = Path::new(path);
    let (records, truncated) = library::read_results(p).map_err(|e| input_error(p, e))?;
    let list = PyList::empty(py);
    for r in &records {
        list.append(pythonize::pythonize(py, r)?)?;
    }
    Ok((list, truncated))
}

#[pymodule]
fn _grdf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("GrdfError", py.get_type::<GrdfError>())?;
    m.add("__version__", library::version())?;
    m.add("REL_MSE_EPSILON", library::REL_MSE_EPSILON)?;
    m.add("STRATEGY_KINDS", scheme::STRATEGY_KINDS.to_vec())?;
    m.add_class::<scheme::PyPath>()?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(schemes, m)?)?;
    m.add_function(wrap_pyfunction!(load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(audit, m)?)?;
    m.add_function(wrap_pyfunction!(read_exr, m)?)?;
    m.add_function(wrap_pyfunction!(write_exr, m)?)?;
    m.add_function(wrap_pyfunction!(metrics, m)?)?;
    m.add_function(wrap_pyfunction!(pointwise, m)?)?;
    m.add_function(wrap_pyfunction!(trimmed_count, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(read_results, m)?)?;
    Ok(())
}
