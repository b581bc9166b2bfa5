//! Sensors: surfaces whose incident flux is measured (Lafortune & Willems §4, the flux through a
//! set S of points and directions). A sensor is a shape marked `"sensor": true`; S is its points
//! and the directions arriving at its front side, within `sensor_cone_deg` of its normal when
//! that is given (the whole hemisphere otherwise). Its importance is W = 1 on S, so the
//! estimate of a "pixel" is the flux Φ(S) = ∫_A ∫_cone L(x←ω) cos θ dω dA in watts (radiance
//! times area times solid angle, in the scene's units).
//!
//! The eye end of a path on a sensor: z0 uniform by area on the sensor (density 1/A), the first
//! direction cosine-weighted within the cone (density cos θ / (π sin² θc)).

use crate::lights::{Cdf, area_cdf};
use geometry::{Accel, SurfacePoint, Vec2};

/// Where the eye subpaths of a render start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Eye {
    /// The pinhole camera: an image of `camera.width × camera.height` pixels.
    Camera,
    /// Sensor k of `Scene::sensors`: every pixel of the film measures its flux
    /// ([`crate::Scene::set_eye`]).
    Sensor(u32),
}

#[derive(Clone, Debug)]
pub struct Sensor {
    /// The shape's `name` in the scene file (`shapes[i]` if it has none).
    pub name: String,
    pub prims: Vec<u32>,
    /// The areas of `prims` over the total.
    cdf: Cdf,
    /// Total area.
    pub area: f32,
    /// The half angle θc of the cone of measured directions, degrees (90: the hemisphere).
    pub cone_deg: f32,
    /// cos θc (0 for the hemisphere).
    pub cos_cone: f32,
    /// sin² θc (1 for the hemisphere).
    pub sin2_cone: f32,
}

impl Sensor {
    /// `cone_deg` in (0, 90]; the caller has checked it.
    pub fn new(name: String, prims: Vec<u32>, cone_deg: f32, accel: &Accel) -> Self {
        let (cdf, area) = area_cdf(&prims, accel);
        let (sin, cos) = cone_deg.to_radians().sin_cos();
        let hemisphere = cone_deg >= 90.0;
        Sensor {
            name,
            prims,
            cdf,
            area,
            cone_deg,
            cos_cone: if hemisphere { 0.0 } else { cos },
            sin2_cone: if hemisphere { 1.0 } else { sin * sin },
        }
    }

    /// A point uniform by area on the sensor from two numbers (the first also picks the
    /// primitive, by area, and is reused within its interval).
    #[inline]
    pub fn sample(&self, accel: &Accel, u: Vec2) -> SurfacePoint {
        let i = self.cdf.pick(u.x);
        let ux = self.cdf.remap(u.x, i);
        accel.sample_point(self.prims[i], Vec2::new(ux, u.y))
    }
}
