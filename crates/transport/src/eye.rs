//! The eye end of a path, z0: the pinhole camera, whose film is the image, or a sensor
//! (Lafortune & Willems' flux through a set S), "a camera with one pixel" whose film holds
//! [`SENSOR_BATCHES`] independent replicates of that pixel.
//!
//! Everything the estimator asks of the eye end is here: where z0 and the first ray come from,
//! what z0 sends towards a point (`We · cos`), the direction density at z0 and where a light-
//! tracing path (t = 1) lands on the film.
//!
//! **Sensors.** The importance of sensor k is W = 1 on its points and on the directions within
//! its cone (the front hemisphere if it has none), so its pixel estimates the flux Φ(S). z0 is
//! uniform by area (density 1/A, so its throughput is A) and the first direction is cosine-
//! weighted within the cone, density cos θ / (π sin²θc), so the first ray's throughput is
//! `A · π sin²θc`. A light subpath joined to z0 (strategy (s,1)) lands in the sample's own
//! pixel, since every pixel of the film measures the same sensor. For a sensor the vertex's
//! `prim` is the sensor's index and `ng`, `ns` its normal.

use crate::sampler::SampleStream;
use crate::vertex::{Link, Vertex, VertexKind, robust_origin};
use geometry::{Ray, Vec2, Vec3};
use radiometry::{Frame, Spectrum, warp};
use scene::{Eye, Scene, Sensor};
use std::f32::consts::PI;

/// Side of a sensor's square film. Each pixel has its own random numbers (scrambles), so the
/// pixels' means are [`SENSOR_BATCHES`] independent estimates of the flux, the batches of its
/// confidence interval; the rows are rendered in parallel.
pub const SENSOR_FILM_SIDE: u32 = 16;
pub const SENSOR_BATCHES: u32 = SENSOR_FILM_SIDE * SENSOR_FILM_SIDE;

/// Width and height of the film.
pub fn film_size(scene: &Scene) -> (u32, u32) {
    match scene.eye {
        Eye::Camera => (scene.camera.width, scene.camera.height),
        Eye::Sensor(_) => (SENSOR_FILM_SIDE, SENSOR_FILM_SIDE),
    }
}

#[inline]
fn sensor_of<'a>(scene: &'a Scene, z0: &Vertex) -> &'a Sensor {
    &scene.sensors[z0.prim as usize]
}

/// z0 for film position `raster`, the first ray and its throughput. The pinhole takes the ray
/// through `raster`; a sensor takes the point from `raster`'s fractional parts (the pixel
/// jitter) and the direction from the next 2-D set of `stream`.
#[inline(always)]
pub fn start(scene: &Scene, raster: Vec2, stream: &mut SampleStream) -> (Vertex, Ray, Spectrum) {
    match scene.eye {
        Eye::Camera => {
            let cam = &scene.camera;
            let d = cam.direction(raster);
            (
                Vertex::camera(cam.position),
                Ray::new(cam.position, d),
                Spectrum::ONE,
            )
        }
        Eye::Sensor(k) => {
            let sensor = &scene.sensors[k as usize];
            let u = Vec2::new(raster.x.fract(), raster.y.fract());
            let sp = sensor.sample(&scene.accel, u);
            let (origin, front) = robust_origin(sp.p, sp.ng, sp.ng);
            let z0 = Vertex {
                kind: VertexKind::Camera,
                p: sp.p,
                ng: sp.ng,
                ns: sp.ng,
                prim: k,
                beta: Spectrum::splat(sensor.area),
                pdf_fwd: 1.0 / sensor.area,
                pdf_rev: 0.0,
                delta: false,
                origin,
                front,
                link: Link::NONE,
            };
            let local = warp::cosine_cone(stream.next_2d_alone(), sensor.sin2_cone);
            let d = Frame::from_z(sp.ng).to_world(local);
            let beta = Spectrum::splat(sensor.area * PI * sensor.sin2_cone);
            (z0, Ray::new(z0.origin_towards(d), d), beta)
        }
    }
}

/// `We(z0 → w) · cos` at z0 for a unit direction `w` (zero outside the image or the cone).
#[inline]
pub fn importance_cos(scene: &Scene, z0: &Vertex, w: Vec3) -> f32 {
    match scene.eye {
        Eye::Camera => {
            let cam = &scene.camera;
            cam.importance(w) * cam.cos_theta(w)
        }
        Eye::Sensor(_) => {
            let c = z0.ng.dot(w);
            if c > sensor_of(scene, z0).cos_cone {
                c
            } else {
                0.0
            }
        }
    }
}

/// z0's end of a joining towards the unit direction `w`: where the path lands (None: in the
/// sample's own pixel, for a sensor), [`importance_cos`] and [`pdf_direction`], with one
/// projection onto the film for the pinhole; None outside the image.
#[inline(always)]
pub fn toward(scene: &Scene, z0: &Vertex, w: Vec3) -> Option<(Option<Vec2>, f32, f32)> {
    match scene.eye {
        Eye::Camera => scene
            .camera
            .project(w)
            .map(|(r, we_cos, pdf)| (Some(r), we_cos, pdf)),
        Eye::Sensor(_) => Some((
            None,
            importance_cos(scene, z0, w),
            pdf_direction(scene, z0, w),
        )),
    }
}

/// Solid-angle density with which z0 samples the direction `w`.
#[inline]
pub fn pdf_direction(scene: &Scene, z0: &Vertex, w: Vec3) -> f32 {
    match scene.eye {
        Eye::Camera => scene.camera.pdf_direction(w),
        Eye::Sensor(_) => {
            let s = sensor_of(scene, z0);
            warp::cosine_cone_pdf(z0.ng.dot(w), s.cos_cone, s.sin2_cone)
        }
    }
}

/// Where a path that reaches z0 from direction `w` (unit, from z0 towards the path) lands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Landing {
    /// At this film position (the pinhole's projection).
    At(Vec2),
    /// In the pixel of the sample it belongs to (a sensor).
    OwnPixel,
    /// Nowhere: outside the image.
    Outside,
}

#[inline]
pub fn landing(scene: &Scene, w: Vec3) -> Landing {
    match scene.eye {
        Eye::Camera => match scene.camera.raster_of_direction(w) {
            Some(r) => Landing::At(r),
            None => Landing::Outside,
        },
        Eye::Sensor(_) => Landing::OwnPixel,
    }
}
