//! Rays with a parametric interval.

use glam::Vec3;

/// A ray `o + t d` for `t` in `(0, t_max)`. `d` is normalised by every constructor in grdf.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub t_max: f32,
}

impl Ray {
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray {
            o,
            d,
            t_max: f32::INFINITY,
        }
    }

    pub fn with_max(o: Vec3, d: Vec3, t_max: f32) -> Self {
        Ray { o, d, t_max }
    }

    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}
