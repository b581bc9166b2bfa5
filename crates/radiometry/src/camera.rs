//! The pinhole camera: primary rays through raster positions, the importance function `We`
//! and its densities, and the projection of a world point to the raster (for light tracing).
//!
//! Importance is normalised over the whole image so that light tracing and path tracing agree:
//! with `A` the image-plane area at distance 1 and θ the angle to the view axis,
//! `We = 1 / (A cos⁴θ)` inside the image, the direction density is `1 / (A cos³θ)` (solid
//! angle) and the pinhole is a delta in position. A light-tracing splat of `We · …` into the
//! film, scaled by `1/spp` of its pass, estimates the same pixel means as camera rays do.

use glam::{Vec2, Vec3};

/// Which image axis the field of view is measured along.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FovAxis {
    Horizontal,
    Vertical,
    /// The smaller of the two image axes (Mitsuba's `fov_axis = "smaller"`).
    Smaller,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    pub width: u32,
    pub height: u32,
    /// Half extents of the image plane at distance 1.
    pub tan_half_x: f32,
    pub tan_half_y: f32,
}

impl Camera {
    /// `up` need not be orthogonal to the view direction but must not be parallel to it;
    /// `fov_deg` is the full angle along `axis`.
    pub fn new(
        position: Vec3,
        look_at: Vec3,
        up: Vec3,
        fov_deg: f32,
        axis: FovAxis,
        width: u32,
        height: u32,
    ) -> Self {
        let forward = (look_at - position).normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        let t = (fov_deg.to_radians() * 0.5).tan();
        let aspect = width as f32 / height as f32;
        let along_x = match axis {
            FovAxis::Horizontal => true,
            FovAxis::Vertical => false,
            FovAxis::Smaller => width <= height,
        };
        let (tan_half_x, tan_half_y) = if along_x {
            (t, t / aspect)
        } else {
            (t * aspect, t)
        };
        Camera {
            position,
            forward,
            right,
            up,
            width,
            height,
            tan_half_x,
            tan_half_y,
        }
    }

    /// Image-plane area at distance 1.
    pub fn image_area(&self) -> f32 {
        4.0 * self.tan_half_x * self.tan_half_y
    }

    /// Unit direction through raster position `r` (pixels; `(0,0)` the top-left corner).
    #[inline]
    pub fn direction(&self, r: Vec2) -> Vec3 {
        let px = (2.0 * r.x / self.width as f32 - 1.0) * self.tan_half_x;
        let py = (1.0 - 2.0 * r.y / self.height as f32) * self.tan_half_y;
        (self.forward + self.right * px + self.up * py).normalize()
    }

    /// Raster position of the direction `d` (unit) from the pinhole, if it is in the image.
    #[inline]
    pub fn raster_of_direction(&self, d: Vec3) -> Option<Vec2> {
        let c = d.dot(self.forward);
        if c <= 0.0 {
            return None;
        }
        let px = d.dot(self.right) / c;
        let py = d.dot(self.up) / c;
        let x = (px / self.tan_half_x + 1.0) * 0.5 * self.width as f32;
        let y = (1.0 - py / self.tan_half_y) * 0.5 * self.height as f32;
        if x >= 0.0 && x < self.width as f32 && y >= 0.0 && y < self.height as f32 {
            Some(Vec2::new(x, y))
        } else {
            None
        }
    }

    /// Whether the direction `d` (of any length) from the pinhole may land in the image: true
    /// for every direction that [`Camera::raster_of_direction`] (of `d` normalised) places in
    /// it, and for some just outside it (within 0.1 % of the image's half-size, far above the
    /// projection's rounding); without divisions, as a cheap filter before the projection.
    #[inline]
    pub fn may_see(&self, d: Vec3) -> bool {
        let c = d.dot(self.forward) * 1.001;
        c > 0.0
            && d.dot(self.right).abs() <= c * self.tan_half_x
            && d.dot(self.up).abs() <= c * self.tan_half_y
    }

    /// `We` for a unit direction leaving the pinhole (zero outside the image).
    #[inline]
    pub fn importance(&self, d: Vec3) -> f32 {
        if self.raster_of_direction(d).is_none() {
            return 0.0;
        }
        self.importance_at(d.dot(self.forward))
    }

    /// Solid-angle density of the primary ray direction `d` when raster positions are uniform
    /// over the image.
    #[inline]
    pub fn pdf_direction(&self, d: Vec3) -> f32 {
        if self.raster_of_direction(d).is_none() {
            return 0.0;
        }
        self.pdf_at(d.dot(self.forward))
    }

    /// Where the unit direction `d` from the pinhole lands on the film, with
    /// `importance(d) · cos_theta(d)` and `pdf_direction(d)` there, from one projection (a
    /// light-tracing joining needs all three); None outside the image.
    #[inline(always)]
    pub fn project(&self, d: Vec3) -> Option<(Vec2, f32, f32)> {
        let r = self.raster_of_direction(d)?;
        let c = d.dot(self.forward);
        Some((r, self.importance_at(c) * c, self.pdf_at(c)))
    }

    /// `We` on the image at cosine `c` to the view axis: `1 / (A cos⁴)`, A the image's area at
    /// unit distance.
    #[inline]
    fn importance_at(&self, c: f32) -> f32 {
        1.0 / (self.image_area() * c * c * c * c)
    }

    /// The direction density on the image at cosine `c`: `1 / (A cos³)`.
    #[inline]
    fn pdf_at(&self, c: f32) -> f32 {
        1.0 / (self.image_area() * c * c * c)
    }

    /// Cosine between `d` and the view axis (the camera "normal").
    #[inline]
    pub fn cos_theta(&self, d: Vec3) -> f32 {
        d.dot(self.forward)
    }
}
