//! What every output records so that it can be reproduced: the grdf version, the scene and its
//! content hash, the estimator and its parameters, the seed, the work done.

use geometry::RayCounts;
use serde::{Deserialize, Serialize};

pub const VERSION: &str = env!("CARGO_PKG_VERSION");

#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rays {
    pub camera: u64,
    pub eye_extension: u64,
    pub light_extension: u64,
    pub shadow: u64,
    pub total: u64,
}

impl From<RayCounts> for Rays {
    fn from(c: RayCounts) -> Self {
        Rays {
            camera: c.camera,
            eye_extension: c.eye_extension,
            light_extension: c.light_extension,
            shadow: c.shadow,
            total: c.total(),
        }
    }
}

impl Rays {
    pub fn counts(&self) -> RayCounts {
        RayCounts {
            camera: self.camera,
            eye_extension: self.eye_extension,
            light_extension: self.light_extension,
            shadow: self.shadow,
        }
    }
}

/// CPU seconds used by this process so far (all threads).
pub fn cpu_seconds() -> f64 {
    cpu_time::ProcessTime::try_now()
        .map(|t| t.as_duration().as_secs_f64())
        .unwrap_or(f64::NAN)
}

/// The most resident memory this process has used so far (Linux `VmHWM`), in bytes; `None`
/// where the system does not say.
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}
