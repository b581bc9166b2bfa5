//! Shared helpers of the integration tests: scenes at test resolutions, renders that keep the
//! mean of every pass (passes are independent with the independent sampler, so their means
//! are i.i.d. samples of the estimator) and simple statistics.
#![allow(dead_code)]

use scene::Scene;
use std::path::{Path, PathBuf};
use transport::{Render, RenderSettings, SamplerKind, WeightScheme};

pub fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

/// A shipped scene with its camera resolution replaced.
pub fn scene_at(name: &str, width: u32, height: u32) -> Scene {
    scene_edited(name, |v| {
        v["camera"]["width"] = width.into();
        v["camera"]["height"] = height.into();
    })
}

/// A shipped scene after `edit` changed its JSON.
pub fn scene_edited(name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> Scene {
    let path = scene_path(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    edit(&mut v);
    Scene::from_json(&v.to_string(), &path).unwrap()
}

/// A scene from JSON text (OBJ paths relative to `scenes/`).
pub fn scene_from(json: &str) -> Scene {
    Scene::from_json(json, &scene_path("inline-test.json")).unwrap()
}

/// Per-pass statistics of a render: for every pass, the mean of each channel over the image,
/// and the mean of each channel over each block of a `blocks × blocks` grid.
pub struct PassStats {
    pub channel: Vec<[f64; 3]>,
    pub block: Vec<Vec<[f64; 3]>>,
    pub image: Vec<glam::Vec3>,
    /// Estimates lost (non-finite, weightless, overflowing): zero for every correct scheme.
    pub lost: transport::Lost,
}

pub fn render_passes(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    passes: u32,
    seed: u64,
    blocks: u32,
) -> PassStats {
    render_passes_with(scene, scheme, passes, blocks, independent(seed))
}

/// Unlimited depth, Russian roulette, independent sampler.
pub fn independent(seed: u64) -> RenderSettings {
    RenderSettings {
        seed,
        max_depth: -1,
        sampler: SamplerKind::Independent,
        russian_roulette: true,
        roulette_depth: 1,
        strategy_images: None,
        planned_spp: None,
    }
}

pub fn render_passes_with(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    passes: u32,
    blocks: u32,
    settings: RenderSettings,
) -> PassStats {
    render_passes_by(scene, scheme, passes, blocks, settings, |r, now| {
        for (i, v) in now.iter_mut().enumerate() {
            *v = [0, 1, 2].map(|c| r.film.pixels[i][c] + r.film.splats[i][c]);
        }
    })
}

/// Per-pass statistics of a render whose per-pixel sums after each pass `sums` writes (the
/// film's pixel and splat sums, or anything made of its strategy films).
pub fn render_passes_by(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    passes: u32,
    blocks: u32,
    settings: RenderSettings,
    sums: impl Fn(&Render, &mut [[f64; 3]]),
) -> PassStats {
    let mut r = Render::new(scene, scheme, settings);
    let (w, h) = (scene.camera.width, scene.camera.height);
    let n = (w * h) as usize;
    let mut prev = vec![[0.0f64; 3]; n];
    // A learning scheme's pilot (a tenth of the passes, at least two) comes first and is left
    // out of the statistics: the passes after it are i.i.d.
    if r.in_pilot {
        for _ in 0..(passes / 10).max(2) {
            r.pass();
        }
        r.end_pilot();
        sums(&r, &mut prev);
    }
    let mut channel = Vec::new();
    let mut block = Vec::new();
    let mut now = vec![[0.0f64; 3]; n];
    for _ in 0..passes {
        r.pass();
        sums(&r, &mut now);
        let (ch, bl) = pass_means(&now, &mut prev, w, h, blocks);
        channel.push(ch);
        block.push(bl);
    }
    PassStats {
        channel,
        block,
        image: r.image(),
        lost: r.lost,
    }
}

/// The means of one pass from the film sums after it (`now`) and before it (`prev`, updated):
/// per channel over the image, and per channel over each block of a `blocks × blocks` grid.
pub fn pass_means(
    now: &[[f64; 3]],
    prev: &mut [[f64; 3]],
    w: u32,
    h: u32,
    blocks: u32,
) -> ([f64; 3], Vec<[f64; 3]>) {
    let n = now.len();
    let mut ch = [0.0; 3];
    let mut bl = vec![[0.0; 3]; (blocks * blocks) as usize];
    for (i, (v, before)) in now.iter().zip(prev.iter_mut()).enumerate() {
        let (x, y) = (i as u32 % w, i as u32 / w);
        let b = ((y * blocks / h) * blocks + x * blocks / w) as usize;
        let d = [0, 1, 2].map(|c| v[c] - before[c]);
        *before = *v;
        for c in 0..3 {
            ch[c] += d[c] / n as f64;
            bl[b][c] += d[c] * (blocks * blocks) as f64 / n as f64;
        }
    }
    (ch, bl)
}

/// Welch t-tests of `stats` against `reference`: each channel's image mean and, with
/// `blocks`, each block's. Returns how many tests reject at `level` and the smallest p-value;
/// prints the channel means and every rejection.
pub fn welch_rejections(
    name: &str,
    stats: &PassStats,
    reference: &PassStats,
    level: f64,
    blocks: bool,
) -> (usize, f64) {
    let (mut rejected, mut min_p) = (0, 1.0f64);
    let nblocks = if blocks { stats.block[0].len() } else { 0 };
    for c in 0..3 {
        let (a, b) = (column(&stats.channel, c), column(&reference.channel, c));
        let p = welch_p(&a, &b);
        let ((m, se), (mr, ser)) = (mean_se(&a), mean_se(&b));
        eprintln!(
            "{name} channel {c}: {m:.5} ± {se:.5} vs reference {mr:.5} ± {ser:.5}, p = {p:.4}"
        );
        min_p = min_p.min(p);
        rejected += (p < level) as usize;
        for k in 0..nblocks {
            let xs: Vec<f64> = stats.block.iter().map(|r| r[k][c]).collect();
            let ys: Vec<f64> = reference.block.iter().map(|r| r[k][c]).collect();
            let p = welch_p(&xs, &ys);
            min_p = min_p.min(p);
            if p < level {
                eprintln!("{name} block {k} channel {c}: p = {p:e}");
                rejected += 1;
            }
        }
    }
    (rejected, min_p)
}

pub fn mean_se(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let v = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (v / n).sqrt())
}

/// Two-sided p-value of Welch's t-test that two samples have the same mean.
pub fn welch_p(a: &[f64], b: &[f64]) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let (ma, sa) = mean_se(a);
    let (mb, sb) = mean_se(b);
    let se2 = sa * sa + sb * sb;
    if se2 == 0.0 {
        return if ma == mb { 1.0 } else { 0.0 };
    }
    let t = (ma - mb) / se2.sqrt();
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let df = se2 * se2 / ((sa.powi(4)) / (na - 1.0) + (sb.powi(4)) / (nb - 1.0));
    2.0 * StudentsT::new(0.0, 1.0, df).unwrap().sf(t.abs())
}

/// Two-sided p-value of a one-sample t-test of mean `mu`.
pub fn t_p(xs: &[f64], mu: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let (m, se) = mean_se(xs);
    if se == 0.0 {
        return if m == mu { 1.0 } else { 0.0 };
    }
    let t = (m - mu) / se;
    2.0 * StudentsT::new(0.0, 1.0, xs.len() as f64 - 1.0)
        .unwrap()
        .sf(t.abs())
}

/// Šidák-corrected per-test level for family-wise level `alpha` over `m` tests.
pub fn sidak(alpha: f64, m: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / m as f64)
}

pub fn column(rows: &[[f64; 3]], c: usize) -> Vec<f64> {
    rows.iter().map(|r| r[c]).collect()
}

/// The weights of `inner` through the generic framework: its raw weights and strategy set,
/// without its O(1) forms (power exponent, exclusive preference), so that the estimator
/// weighs every strategy by `raw_weights`; with `walks_on`, it never ends a walk early
/// (`extends_eye` always true).
pub struct Generic {
    pub inner: Box<dyn WeightScheme>,
    pub walks_on: bool,
}

impl WeightScheme for Generic {
    fn name(&self) -> String {
        self.inner.name()
    }
    fn strategies(&self) -> transport::StrategySet {
        self.inner.strategies()
    }
    fn needs_pdfs(&self) -> bool {
        self.inner.needs_pdfs()
    }
    fn raw_weights(&self, path: &transport::PathView, raw: &mut [f64]) {
        self.inner.raw_weights(path, raw)
    }
    fn extends_eye(&self, eye: &transport::weights::SubpathView) -> bool {
        self.walks_on || self.inner.extends_eye(eye)
    }
}

/// The film of `passes` passes of `scheme` as bits (its pixels, then its light-tracing
/// splats), with the ray counts and lost estimates, after `setup` had the render before its
/// first pass (the tests of the estimators in lanes switch them off there).
pub fn film_bits(
    scene: &Scene,
    scheme: &str,
    settings: &RenderSettings,
    passes: u32,
    setup: impl FnOnce(&mut Render),
) -> (Vec<[u64; 3]>, geometry::RayCounts, transport::Lost) {
    let scheme = transport::parse_scheme(scheme).unwrap();
    let mut r = Render::new(scene, scheme.as_ref(), settings.clone());
    setup(&mut r);
    for _ in 0..passes {
        r.pass();
    }
    let bits = r
        .film
        .pixels
        .iter()
        .chain(&r.film.splats)
        .map(|p| p.map(f64::to_bits))
        .collect();
    (bits, r.counts, r.lost)
}

/// The Cornell box at `width`×`height` with a panel on its floor, material `mtl` (MTL text of
/// material `panel`), whose vertex normals are tilted from its geometric normal by up to ~25°
/// (shading normals), its files written into `dir`.
pub fn cornell_with_tilted_panel(dir: &Path, mtl: &str, width: u32, height: u32) -> Scene {
    std::fs::write(
        dir.join("panel.obj"),
        "mtllib panel.mtl\nv -0.8 -0.98 -0.8\nv 0.8 -0.98 -0.8\nv 0.8 -0.98 0.8\nv -0.8 -0.98 0.8\n\
         vn 0.4 1 0.1\nvn -0.2 1 0.3\nvn 0.1 1 -0.4\nvn -0.3 1 -0.2\nusemtl panel\n\
         f 1//1 4//4 3//3\nf 1//1 3//3 2//2\n",
    )
    .unwrap();
    std::fs::write(dir.join("panel.mtl"), mtl).unwrap();
    let text = std::fs::read_to_string(scene_path("cornell-box.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["camera"]["width"] = width.into();
    v["camera"]["height"] = height.into();
    v["shapes"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({"type": "obj", "file": "panel.obj"}));
    Scene::from_json(&v.to_string(), &dir.join("shading.json")).unwrap()
}
