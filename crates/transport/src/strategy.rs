//! Strategies (s,t): a path of n = s+t vertices built from s light-subpath vertices and t
//! eye-subpath vertices, and which of them an estimator evaluates.

/// The strategy with `s` light vertices and `t` eye vertices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Strategy {
    pub s: usize,
    pub t: usize,
}

/// The kinds of strategy an estimator evaluates; a weight scheme names the ones it uses, and
/// only those count as able to sample a path when weights are normalised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StrategySet {
    /// (0,t), t ≥ 2: the eye subpath hits an emitter.
    pub emitter_hits: bool,
    /// (1,t), t ≥ 2: next-event estimation with a freshly sampled light point.
    pub next_event: bool,
    /// (s,t), s ≥ 2, t ≥ 2: a light-subpath vertex joined to an eye-subpath vertex.
    pub connections: bool,
    /// (s,1), s ≥ 1: a light-subpath vertex joined to the camera and splatted.
    pub light_tracing: bool,
}

impl StrategySet {
    pub const ALL: StrategySet = StrategySet {
        emitter_hits: true,
        next_event: true,
        connections: true,
        light_tracing: true,
    };
    /// Every strategy except light tracing (the paper's: it never uses t = 1).
    pub const NO_LIGHT_TRACING: StrategySet = StrategySet {
        light_tracing: false,
        ..StrategySet::ALL
    };
    pub const PATH_TRACING: StrategySet = StrategySet {
        emitter_hits: true,
        next_event: true,
        connections: false,
        light_tracing: false,
    };

    /// Whether strategy (s, t) is of a kind in this set.
    #[inline]
    pub fn contains(&self, s: usize, t: usize) -> bool {
        match (s, t) {
            (_, 0) => false,
            (0, 1) => false,
            (_, 1) => self.light_tracing,
            (0, _) => self.emitter_hits,
            (1, _) => self.next_event,
            _ => self.connections,
        }
    }

    /// A light subpath is needed for connections and light tracing.
    pub fn needs_light_subpath(&self) -> bool {
        self.connections || self.light_tracing
    }
}
