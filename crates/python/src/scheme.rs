//! Weight schemes written in Python: [`PyScheme`] implements `transport::WeightScheme` over a
//! Python object with `strategies`, `needs_pdfs` and `raw_weights(path)`, and [`PyPath`] is
//! what that method sees of a path (a copy of `transport::PathView`).
//!
//! `raw_weights` is called from the render's worker threads, which hold no GIL: each call
//! takes it. A Python exception (or a malformed return value) must not unwind through the
//! renderer: the first one is kept, every later path gets zero raw weights without calling
//! Python, and the caller stops the render after the pass ([`PyScheme::failed`]) and raises
//! the kept exception ([`PyScheme::take_error`]).

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use radiometry::Bsdf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use transport::vertex::VertexKind;
use transport::{PathView, StrategySet, WeightScheme};

/// The strategy kinds by the names a Python scheme uses in `strategies`.
pub const STRATEGY_KINDS: [&str; 4] =
    ["emitter_hits", "next_event", "connections", "light_tracing"];

/// A Python object used as a weight scheme.
pub struct PyScheme {
    obj: Py<PyAny>,
    name: String,
    set: StrategySet,
    pdfs: bool,
    failed: AtomicBool,
    error: Mutex<Option<PyErr>>,
}

/// `"all"` or a sequence of [`STRATEGY_KINDS`] names.
fn strategy_set(value: &Bound<'_, PyAny>, scheme: &str) -> PyResult<StrategySet> {
    if let Ok(s) = value.cast::<PyString>() {
        let s = s.to_str()?;
        return match s {
            "all" => Ok(StrategySet::ALL),
            k if STRATEGY_KINDS.contains(&k) => strategy_list(&[k.to_string()], scheme),
            _ => Err(PyValueError::new_err(format!(
                "{scheme}.strategies = {s:?}: expected \"all\" or a list of {}",
                STRATEGY_KINDS.join(", ")
            ))),
        };
    }
    let names: Vec<String> = value.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{scheme}.strategies: expected \"all\" or a list of strategy kinds ({}), got {}",
            STRATEGY_KINDS.join(", "),
            value
                .get_type()
                .name()
                .map_or_else(|_| "?".to_string(), |n| n.to_string())
        ))
    })?;
    strategy_list(&names, scheme)
}

fn strategy_list(names: &[String], scheme: &str) -> PyResult<StrategySet> {
    let mut set = StrategySet {
        emitter_hits: false,
        next_event: false,
        connections: false,
        light_tracing: false,
    };
    for n in names {
        match n.as_str() {
            "emitter_hits" => set.emitter_hits = true,
            "next_event" => set.next_event = true,
            "connections" => set.connections = true,
            "light_tracing" => set.light_tracing = true,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "{scheme}.strategies: unknown strategy kind {n:?} (known: {})",
                    STRATEGY_KINDS.join(", ")
                )));
            }
        }
    }
    if names.is_empty() {
        return Err(PyValueError::new_err(format!(
            "{scheme}.strategies is empty: a scheme needs at least one kind of strategy"
        )));
    }
    Ok(set)
}

impl PyScheme {
    /// Reads the scheme's declarations once: `raw_weights` (callable, required),
    /// `strategies` (default `"all"`), `needs_pdfs` (default False), `name` (default
    /// `python:ClassName`).
    pub fn new(obj: &Bound<'_, PyAny>) -> PyResult<PyScheme> {
        let class = obj.get_type().name()?.to_string();
        let name = match obj.getattr_opt("name")? {
            Some(n) if !n.is_none() => n
                .extract::<String>()
                .map_err(|_| PyTypeError::new_err(format!("{class}.name must be a string")))?,
            _ => format!("python:{class}"),
        };
        match obj.getattr_opt("raw_weights")? {
            Some(f) if f.is_callable() => {}
            _ => {
                return Err(PyTypeError::new_err(format!(
                    "{class} is not a weight scheme: it needs a method raw_weights(path) (or pass a \
                     scheme name such as \"balance\"; see grdf.schemes())"
                )));
            }
        }
        let set = match obj.getattr_opt("strategies")? {
            Some(v) if !v.is_none() => strategy_set(&v, &class)?,
            _ => StrategySet::ALL,
        };
        let pdfs = match obj.getattr_opt("needs_pdfs")? {
            Some(v) if !v.is_none() => v.extract::<bool>().map_err(|_| {
                PyTypeError::new_err(format!("{class}.needs_pdfs must be True or False"))
            })?,
            _ => false,
        };
        Ok(PyScheme {
            obj: obj.clone().unbind(),
            name,
            set,
            pdfs,
            failed: AtomicBool::new(false),
            error: Mutex::new(None),
        })
    }

    /// Whether a call of `raw_weights` has failed (the render should stop).
    pub fn failed(&self) -> bool {
        self.failed.load(Ordering::SeqCst)
    }

    /// The first error of `raw_weights`, if any (taken once).
    pub fn take_error(&self) -> Option<PyErr> {
        self.error.lock().ok().and_then(|mut e| e.take())
    }

    fn record(&self, e: PyErr) {
        if !self.failed.swap(true, Ordering::SeqCst)
            && let Ok(mut slot) = self.error.lock()
        {
            *slot = Some(e);
        }
    }

    fn call(&self, py: Python<'_>, path: &PathView, raw: &mut [f64]) -> PyResult<()> {
        let view = Py::new(py, PyPath::of(path, self.pdfs))?;
        let out = self.obj.bind(py).call_method1("raw_weights", (view,))?;
        let values: Vec<f64> = out.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{}.raw_weights must return a sequence of numbers, got {}",
                self.name,
                out.get_type()
                    .name()
                    .map_or_else(|_| "?".to_string(), |n| n.to_string())
            ))
        })?;
        if values.len() != raw.len() {
            return Err(PyValueError::new_err(format!(
                "{}.raw_weights returned {} values for a path of n = {} vertices: expected n + 1 = {} \
                 (one per strategy s = 0..n)",
                self.name,
                values.len(),
                path.n,
                raw.len()
            )));
        }
        raw.copy_from_slice(&values);
        Ok(())
    }
}

impl WeightScheme for PyScheme {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn strategies(&self) -> StrategySet {
        self.set
    }
    fn needs_pdfs(&self) -> bool {
        self.pdfs
    }
    fn raw_weights(&self, path: &PathView, raw: &mut [f64]) {
        raw.fill(0.0);
        if self.failed() {
            return;
        }
        Python::attach(|py| {
            // Another thread may have failed while this one waited for the GIL.
            if self.failed() {
                return;
            }
            if let Err(e) = self.call(py, path, raw) {
                raw.fill(0.0);
                self.record(e);
            }
        });
    }
}

/// A path as a weight scheme sees it: `n` vertices x0 (on the emitter) … x(n−1) (the
/// pinhole), the strategy `s` that sampled it (strategy i is (i, n−i)), which strategies can
/// sample it (`valid`, length n + 1), `rel_pdf[i] = p_i / p_s` (length n + 1, None unless the
/// scheme sets `needs_pdfs`), each vertex's `delta` flag and kind, and each surface vertex's
/// BSDF (`bsdf(j)`, `specularity(j, n0)`).
#[pyclass(name = "Path", module = "grdf", frozen)]
pub struct PyPath {
    n: usize,
    s: usize,
    valid: Vec<bool>,
    rel_pdf: Option<Vec<f64>>,
    delta: Vec<bool>,
    kinds: Vec<&'static str>,
    bsdfs: Vec<Option<Bsdf>>,
}

impl PyPath {
    fn of(path: &PathView, pdfs: bool) -> PyPath {
        let n = path.n;
        PyPath {
            n,
            s: path.s,
            valid: path.valid[..=n].to_vec(),
            rel_pdf: if pdfs {
                path.rel_pdf.map(|r| r[..=n].to_vec())
            } else {
                None
            },
            delta: (0..n).map(|j| path.vertex(j).delta).collect(),
            kinds: (0..n)
                .map(|j| match path.vertex(j).kind {
                    VertexKind::Camera => "camera",
                    VertexKind::Light => "light",
                    VertexKind::Surface => "surface",
                })
                .collect(),
            bsdfs: (0..n).map(|j| path.bsdf(j).copied()).collect(),
        }
    }

    fn index(&self, j: usize) -> PyResult<usize> {
        if j < self.n {
            Ok(j)
        } else {
            Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "vertex {j} of a path of {} vertices",
                self.n
            )))
        }
    }
}

fn rgb(v: glam::Vec3) -> [f32; 3] {
    v.to_array()
}

#[pymethods]
impl PyPath {
    /// Number of vertices n.
    #[getter]
    fn n(&self) -> usize {
        self.n
    }
    /// The strategy (s, n − s) that produced the sample being weighted.
    #[getter]
    fn s(&self) -> usize {
        self.s
    }
    /// `valid[i]`: strategy (i, n − i) can sample this path (length n + 1; `valid[n]` is False).
    #[getter]
    fn valid(&self) -> Vec<bool> {
        self.valid.clone()
    }
    /// `rel_pdf[i] = p_i / p_s` (length n + 1), or None if the scheme does not set needs_pdfs.
    #[getter]
    fn rel_pdf(&self) -> Option<Vec<f64>> {
        self.rel_pdf.clone()
    }
    /// Each vertex's delta flag (mirror, glass: no connection can end there), length n.
    #[getter]
    fn delta(&self) -> Vec<bool> {
        self.delta.clone()
    }
    /// Each vertex's kind: "light" (x0), "surface", "camera" (x(n−1)), length n.
    #[getter]
    fn kinds(&self) -> Vec<&'static str> {
        self.kinds.clone()
    }
    /// Eye-subpath length of strategy i (n − i).
    fn t(&self, i: usize) -> usize {
        self.n.saturating_sub(i)
    }
    /// The specularity σ ∈ [0, 1] of vertex j's BSDF as the `specularity` scheme reads it
    /// (0 Lambert, 1 mirror and glass, glossy Phong in between with parameter n0); 0 for the
    /// emitter end and the pinhole, which have no BSDF.
    #[pyo3(signature = (j, n0 = 10.0))]
    fn specularity(&self, j: usize, n0: f32) -> PyResult<f32> {
        let j = self.index(j)?;
        Ok(self.bsdfs[j].map_or(0.0, |b| b.specularity(n0)))
    }
    /// Vertex j's BSDF as a dict ({"type": "lambert", "albedo": ...}, "phong" with kd, ks, n,
    /// "mirror" with reflectance, "glass" with ior), None for the emitter end and the pinhole.
    fn bsdf<'py>(&self, py: Python<'py>, j: usize) -> PyResult<Option<Bound<'py, PyDict>>> {
        let j = self.index(j)?;
        let Some(b) = self.bsdfs[j] else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        match b {
            Bsdf::Lambert(l) => {
                d.set_item("type", "lambert")?;
                d.set_item("albedo", rgb(l.albedo))?;
            }
            Bsdf::Phong(p) => {
                d.set_item("type", "phong")?;
                d.set_item("kd", rgb(p.kd))?;
                d.set_item("ks", rgb(p.ks))?;
                d.set_item("n", p.n)?;
            }
            Bsdf::Mirror(m) => {
                d.set_item("type", "mirror")?;
                d.set_item("reflectance", rgb(m.r))?;
            }
            Bsdf::Glass(g) => {
                d.set_item("type", "glass")?;
                d.set_item("ior", g.eta)?;
            }
        }
        d.set_item("delta", b.is_delta())?;
        Ok(Some(d))
    }
    fn __len__(&self) -> usize {
        self.n
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let valid = PyList::new(py, &self.valid)?;
        Ok(format!(
            "grdf.Path(n={}, s={}, valid={}, delta={:?})",
            self.n, self.s, valid, self.delta
        ))
    }
}
