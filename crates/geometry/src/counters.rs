//! Counters of rays traced, by kind: the paper's measure of work.

use std::ops::AddAssign;

/// What a traced ray is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayKind {
    /// The first ray of an eye subpath, through a pixel.
    Camera,
    /// A continuation ray of an eye subpath (after a BSDF sample).
    EyeExtension,
    /// The emission ray or a continuation ray of a light subpath.
    LightExtension,
    /// A visibility test between two vertices (next-event estimation, connections, splats).
    Shadow,
}

/// Rays traced, by kind. Each worker keeps its own and they are summed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayCounts {
    pub camera: u64,
    pub eye_extension: u64,
    pub light_extension: u64,
    pub shadow: u64,
}

impl RayCounts {
    #[inline]
    pub fn count(&mut self, kind: RayKind) {
        match kind {
            RayKind::Camera => self.camera += 1,
            RayKind::EyeExtension => self.eye_extension += 1,
            RayKind::LightExtension => self.light_extension += 1,
            RayKind::Shadow => self.shadow += 1,
        }
    }

    /// Closest-hit rays: camera and extension rays of both subpaths.
    pub fn closest_hit(&self) -> u64 {
        self.camera + self.eye_extension + self.light_extension
    }

    /// All rays: the paper's equal-work measure.
    pub fn total(&self) -> u64 {
        self.closest_hit() + self.shadow
    }
}

impl AddAssign for RayCounts {
    fn add_assign(&mut self, o: Self) {
        self.camera += o.camera;
        self.eye_extension += o.eye_extension;
        self.light_extension += o.light_extension;
        self.shadow += o.shadow;
    }
}
