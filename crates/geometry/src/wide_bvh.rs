//! The eight-wide BVH that rays traverse: every node holds the boxes of its eight children
//! side by side (one ray against eight boxes in one set of SIMD operations), and every leaf up
//! to eight triangles side by side (one ray against eight triangles at once: each lane computes
//! exactly what [`Triangle::intersect_edges`](crate::Triangle::intersect_edges) computes, so
//! hits are the same bits as the scalar test's). Spheres are tested one at a time.
//!
//! The lanes are [`F8`](crate::lanes::F8): one AVX register where the target has AVX, two of
//! glam's SSE2 (x86-64), NEON (AArch64) or plain four-lane vectors elsewhere; each lane does
//! the IEEE operations the scalar code does, so images do not depend on the machine. The slab
//! test is the robust one of pbrt (Ize, "Robust BVH ray traversal"): the far distance is
//! rounded up (by `1 + 2γ₅` instead of pbrt's `1 + 2γ₃`: folded into the reciprocal direction,
//! it meets one more rounding), and an axis along which the ray lies in a box's plane (`0 · ∞`,
//! a NaN) does not cull, because the lanes' `a.max(b)` and `a.min(b)` are `a > b ? a : b` and
//! `a < b ? a : b` on every backend (pbrt's own form): the accumulated bound goes second and
//! survives a NaN (`tests/bvh.rs` pins this).
//!
//! The tree is collapsed from a binary BVH ([`crate::bvh_build`]) by the surface area
//! heuristic, optimally for that binary tree (dynamic programming over its nodes, as Ylitie
//! et al., "Efficient incoherent ray traversal on GPUs through compressed wide BVHs", 2017):
//! every binary subtree is either a leaf (at most eight primitives), an eight-wide node, or
//! spread over several child slots of the node above, whichever makes the expected cost of a
//! ray least, the cost of a box test of a node, of a leaf's packet and of its spheres weighted
//! by the surface area of the box that leads there ([`NODE_COST`], [`LEAF_COST`],
//! [`SPHERE_COST`]). Eight lanes against four (2026-12-20): a closest-hit ray of path tracing
//! tests 1.15 nodes and 1.63 packets on the Cornell box (2.46 and 1.94 of the four-wide tree),
//! 1.67 and 1.38 on test-b (2.85 and 1.56); a shadow ray 1.09 and 0.58 (2.30 and 0.64), 1.57
//! and 0.46 (2.67 and 0.63).

use crate::lanes::{F8, LANES};
use crate::shape::{Shape, Sphere};
use glam::Vec3;
use obvhs::bvh2::Bvh2;

/// Primitives per leaf (one packet of triangle lanes).
pub const LEAF_SIZE: usize = LANES;
/// Children per inner node (one box test of them all).
pub const WIDTH: usize = LANES;
/// The deepest tree traversal accepts: the stack then never holds more than
/// `(WIDTH − 1)·depth + 1` entries.
pub const MAX_DEPTH: usize = 42;
const STACK: usize = (WIDTH - 1) * MAX_DEPTH + 1;
/// Trees at most this deep traverse with a short stack (less to set up per ray: the small
/// scenes' trees have one or two levels), and trees at most `MID_DEPTH` deep (up to 8¹⁰
/// leaves) with a middle one.
const SHALLOW_DEPTH: usize = 4;
const SHALLOW_STACK: usize = (WIDTH - 1) * SHALLOW_DEPTH + 1;
const MID_DEPTH: usize = 10;
const MID_STACK: usize = (WIDTH - 1) * MID_DEPTH + 1;

/// A child reference: an inner node's index, or `LEAF | packet index`, or
/// `LEAF | SPHERES | sphere-leaf index`; `EMPTY` for an unused slot.
const LEAF: u32 = 1 << 31;
const SPHERES: u32 = 1 << 30;
const EMPTY: u32 = u32::MAX;

/// Expected costs of a ray entering a box, in units of one node's box tests: testing the
/// node's children, a leaf's packet of triangles, each sphere of a leaf (from instruction
/// counts of the traversal: about 40 per node, 90 per packet, 45 per sphere).
pub const NODE_COST: f32 = 1.0;
pub const LEAF_COST: f32 = 2.2;
pub const SPHERE_COST: f32 = 1.1;

/// `1 + 2γ₅` (`γₙ = nε/(1 − nε)`, `ε = 2⁻²⁴`). pbrt's `1 + 2γ₃` covers the roundings of the
/// near and far distances; folding the factor into the reciprocal direction adds one rounding
/// on the far side, for which `γ₅` leaves margin.
const ROUND_UP: f32 = 1.0 + 2.0 * (5.0 * f32::EPSILON * 0.5) / (1.0 - 5.0 * f32::EPSILON * 0.5);

/// Eight child boxes: `[lo.x, lo.y, lo.z, hi.x, hi.y, hi.z]`, a lane per child (empty slots
/// hold the empty box, which no ray hits).
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: [F8; 6],
    child: [u32; WIDTH],
}

impl Node {
    /// Child `i`'s box (lower and upper corner).
    fn child_box(&self, i: usize) -> (Vec3, Vec3) {
        let lane = |k: usize| self.bounds[k].to_array()[i];
        (
            Vec3::new(lane(0), lane(1), lane(2)),
            Vec3::new(lane(3), lane(4), lane(5)),
        )
    }
}

/// Eight triangles as first vertex, two edges and normal `e1 × e2` per lane; padding lanes are
/// degenerate (normal zero: never hit) and name `EMPTY`.
#[derive(Clone, Copy, Debug)]
struct Packet {
    p0: [F8; 3],
    e1: [F8; 3],
    e2: [F8; 3],
    n: [F8; 3],
    prim: [u32; LANES],
}

/// A leaf holding spheres (`spheres[start..end]`) and possibly a packet of triangles.
#[derive(Clone, Copy, Debug)]
struct SphereLeaf {
    start: u32,
    end: u32,
    packet: u32,
}

/// The closest hit found by [`WideBvh::closest`]: distance, primitive (input order) and the
/// barycentrics of a triangle's `p[1]` and `p[2]` (zero for spheres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub prim: u32,
    pub b1: f32,
    pub b2: f32,
}

#[derive(Clone, Debug)]
pub struct WideBvh {
    nodes: Vec<Node>,
    packets: Vec<Packet>,
    sphere_leaves: Vec<SphereLeaf>,
    spheres: Vec<(Sphere, u32)>,
    root: u32,
    depth: usize,
}

/// A ray as the lanes see it: origin, direction and reciprocal direction splatted, and which
/// of a box's bounds is near along each axis.
struct Lanes {
    o: [F8; 3],
    d: [F8; 3],
    inv: [F8; 3],
    /// `inv · ROUND_UP`: far distances rounded up.
    inv_far: [F8; 3],
    near: [usize; 3],
    far: [usize; 3],
    o3: Vec3,
    d3: Vec3,
}

impl Lanes {
    #[inline(always)]
    fn new(o: Vec3, d: Vec3) -> Lanes {
        let inv = Vec3::from(glam::Vec3A::ONE / glam::Vec3A::from(d));
        let inv_far = inv * ROUND_UP;
        let neg = [
            d.x.is_sign_negative(),
            d.y.is_sign_negative(),
            d.z.is_sign_negative(),
        ];
        let near = [
            if neg[0] { 3 } else { 0 },
            if neg[1] { 4 } else { 1 },
            if neg[2] { 5 } else { 2 },
        ];
        Lanes {
            o: [F8::splat(o.x), F8::splat(o.y), F8::splat(o.z)],
            d: [F8::splat(d.x), F8::splat(d.y), F8::splat(d.z)],
            inv: [F8::splat(inv.x), F8::splat(inv.y), F8::splat(inv.z)],
            inv_far: [
                F8::splat(inv_far.x),
                F8::splat(inv_far.y),
                F8::splat(inv_far.z),
            ],
            near,
            far: [(near[0] + 3) % 6, (near[1] + 3) % 6, (near[2] + 3) % 6],
            o3: o,
            d3: d,
        }
    }

    /// Which of the node's children the ray enters within `(0, t_max)` (a bit per lane) and
    /// where.
    #[inline(always)]
    fn boxes(&self, node: &Node, t_max: f32) -> (u32, F8) {
        let b = &node.bounds;
        let tn = |k: usize| (b[self.near[k]] - self.o[k]) * self.inv[k];
        let tf = |k: usize| (b[self.far[k]] - self.o[k]) * self.inv_far[k];
        // max/min return their second operand where the comparison fails (a NaN): the
        // accumulated bound goes second, so a NaN axis is ignored.
        let t_near = tn(0).max(tn(1).max(tn(2).max(F8::ZERO)));
        let t_far = tf(0).min(tf(1).min(tf(2).min(F8::splat(t_max))));
        (t_near.cmple(t_far), t_near)
    }

    /// [`Triangle::intersect_edges`](crate::Triangle::intersect_edges) before its divisions,
    /// in eight lanes: the lanes that may hit within `(0, t_max)` (a bit each), with the signed
    /// numerators of `t`, `b1`, `b2` and `|den|`.
    #[inline(always)]
    fn triangles(&self, p: &Packet, t_max: f32) -> (u32, [F8; 4]) {
        let [dx, dy, dz] = self.d;
        let [e1x, e1y, e1z] = p.e1;
        let [e2x, e2y, e2z] = p.e2;
        let [nx, ny, nz] = p.n;
        let cx = p.p0[0] - self.o[0];
        let cy = p.p0[1] - self.o[1];
        let cz = p.p0[2] - self.o[2];
        // r = c × d
        let rx = cy * dz - dy * cz;
        let ry = cz * dx - dz * cx;
        let rz = cx * dy - dx * cy;
        let den = dx * nx + dy * ny + dz * nz;
        let (sign, abs) = (den.signum(), den.abs());
        let u = (e2x * rx + e2y * ry + e2z * rz) * sign;
        let v = -(e1x * rx + e1y * ry + e1z * rz) * sign;
        let tn = (cx * nx + cy * ny + cz * nz) * sign;
        let inside =
            den.cmpne(F8::ZERO) & u.cmpge(F8::ZERO) & v.cmpge(F8::ZERO) & (u + v).cmple(abs);
        let hit = inside & tn.cmpgt(F8::ZERO) & tn.cmplt(abs * F8::splat(t_max));
        (hit, [tn, u, v, abs])
    }

    /// The lanes of `mask` whose hit distance `tn / abs` lies within `(0, t_max)`, with it.
    #[inline(always)]
    fn distances(mask: u32, tn: F8, abs: F8, t_max: f32) -> (u32, F8) {
        let t = tn / abs;
        let ok = t.cmpgt(F8::ZERO) & t.cmplt(F8::splat(t_max));
        (mask & ok, t)
    }
}

impl WideBvh {
    /// Collapses `bvh2` (over `shapes`, its primitive indices into them) into an eight-wide tree;
    /// None where the result would be deeper than [`MAX_DEPTH`], or where a binary leaf holds
    /// more than [`LEAF_SIZE`] primitives (the builder in [`crate::bvh_build`] makes leaves of
    /// one).
    pub fn collapse(bvh2: &Bvh2, shapes: &[Shape]) -> Option<WideBvh> {
        if bvh2
            .nodes
            .iter()
            .any(|n| n.is_leaf() && n.prim_count as usize > LEAF_SIZE)
        {
            return None;
        }
        let mut w = WideBvh {
            nodes: Vec::new(),
            packets: Vec::new(),
            sphere_leaves: Vec::new(),
            spheres: Vec::new(),
            root: EMPTY,
            depth: 0,
        };
        if bvh2.nodes.is_empty() {
            return Some(w);
        }
        let counts = subtree_counts(bvh2, shapes);
        let (plan, _) = plan(bvh2, &counts);
        let mut c = Collapse {
            bvh2,
            shapes,
            plan: &plan,
            out: &mut w,
        };
        let root = c.subtree(0, 1)?;
        w.root = root;
        Some(w)
    }

    /// Levels of inner nodes on the longest path from the root (0 for a single leaf).
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Closest hit within `(0, t_max)`.
    #[inline]
    pub fn closest(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<Hit> {
        if self.depth <= SHALLOW_DEPTH {
            self.closest_in::<SHALLOW_STACK>(o, d, t_max)
        } else if self.depth <= MID_DEPTH {
            self.closest_in::<MID_STACK>(o, d, t_max)
        } else {
            self.closest_in::<STACK>(o, d, t_max)
        }
    }

    /// True when nothing lies within `(0, t_max)`.
    #[inline]
    pub fn unoccluded(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        if self.depth <= SHALLOW_DEPTH {
            self.unoccluded_in::<SHALLOW_STACK>(o, d, t_max)
        } else if self.depth <= MID_DEPTH {
            self.unoccluded_in::<MID_STACK>(o, d, t_max)
        } else {
            self.unoccluded_in::<STACK>(o, d, t_max)
        }
    }

    fn closest_in<const S: usize>(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<Hit> {
        if self.root == EMPTY {
            return None;
        }
        let r = Lanes::new(o, d);
        let mut best: Option<Hit> = None;
        let mut t_best = t_max;
        let mut stack = [(0u32, 0f32); S];
        let mut sp = 0;
        let mut cur = self.root;
        loop {
            if cur & LEAF == 0 {
                let node = &self.nodes[cur as usize];
                let (mask, t_near) = r.boxes(node, t_best);
                if mask == 0 {
                    // nothing entered: pop below
                } else if mask & (mask - 1) == 0 {
                    cur = node.child[mask.trailing_zeros() as usize];
                    continue;
                } else {
                    // Visit the nearest child entered next; push the others, farther ones first.
                    let t_near = t_near.to_array();
                    let mut m = mask;
                    let a = m.trailing_zeros() as usize;
                    m &= m - 1;
                    let b = m.trailing_zeros() as usize;
                    m &= m - 1;
                    let (near, far) = if t_near[b] < t_near[a] {
                        (b, a)
                    } else {
                        (a, b)
                    };
                    if m == 0 {
                        stack[sp] = (node.child[far], t_near[far]);
                        sp += 1;
                        cur = node.child[near];
                        continue;
                    }
                    // Three or more: insertion-sorted onto the stack, nearest on top.
                    let base = sp;
                    let mut m = mask;
                    while m != 0 {
                        let i = m.trailing_zeros() as usize;
                        m &= m - 1;
                        let entry = (node.child[i], t_near[i]);
                        let mut j = sp;
                        while j > base && stack[j - 1].1 < entry.1 {
                            stack[j] = stack[j - 1];
                            j -= 1;
                        }
                        stack[j] = entry;
                        sp += 1;
                    }
                }
            } else if let Some(h) = self.leaf_closest(cur, &r, t_best) {
                t_best = h.t;
                best = Some(h);
            }
            loop {
                if sp == 0 {
                    return best;
                }
                sp -= 1;
                let (c, t_near) = stack[sp];
                if t_near <= t_best {
                    cur = c;
                    break;
                }
            }
        }
    }

    fn unoccluded_in<const S: usize>(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        if self.root == EMPTY {
            return true;
        }
        let r = Lanes::new(o, d);
        let mut stack = [0u32; S];
        let mut sp = 0;
        let mut cur = self.root;
        loop {
            if cur & LEAF == 0 {
                let node = &self.nodes[cur as usize];
                let (mut m, _) = r.boxes(node, t_max);
                if m.count_ones() == 1 {
                    cur = node.child[m.trailing_zeros() as usize];
                    continue;
                }
                while m != 0 {
                    stack[sp] = node.child[m.trailing_zeros() as usize];
                    sp += 1;
                    m &= m - 1;
                }
            } else if self.leaf_occludes(cur, &r, t_max) {
                return false;
            }
            if sp == 0 {
                return true;
            }
            sp -= 1;
            cur = stack[sp];
        }
    }

    #[inline(always)]
    fn leaf_closest(&self, leaf: u32, r: &Lanes, t_max: f32) -> Option<Hit> {
        if leaf & SPHERES == 0 {
            return self.packet_closest((leaf & !LEAF) as usize, r, t_max);
        }
        let l = self.sphere_leaves[(leaf & !(LEAF | SPHERES)) as usize];
        let mut best = if l.packet == EMPTY {
            None
        } else {
            self.packet_closest(l.packet as usize, r, t_max)
        };
        let mut t_best = best.map_or(t_max, |h| h.t);
        for (s, prim) in &self.spheres[l.start as usize..l.end as usize] {
            if let Some(t) = s.intersect(r.o3, r.d3, t_best) {
                t_best = t;
                best = Some(Hit {
                    t,
                    prim: *prim,
                    b1: 0.0,
                    b2: 0.0,
                });
            }
        }
        best
    }

    #[inline(always)]
    fn packet_closest(&self, packet: usize, r: &Lanes, t_max: f32) -> Option<Hit> {
        let p = &self.packets[packet];
        let (mask, [tn, u, v, abs]) = r.triangles(p, t_max);
        if mask == 0 {
            return None;
        }
        let (mask, t) = Lanes::distances(mask, tn, abs, t_max);
        if mask == 0 {
            return None;
        }
        let t = t.to_array();
        let mut lane = mask.trailing_zeros() as usize;
        let mut m = mask & (mask - 1);
        while m != 0 {
            let i = m.trailing_zeros() as usize;
            if t[i] < t[lane] {
                lane = i;
            }
            m &= m - 1;
        }
        let abs = abs.to_array()[lane];
        Some(Hit {
            t: t[lane],
            prim: p.prim[lane],
            b1: u.to_array()[lane] / abs,
            b2: v.to_array()[lane] / abs,
        })
    }

    /// Whether a lane of the packet hits within `(0, t_max)`.
    #[inline(always)]
    fn packet_occludes(&self, packet: usize, r: &Lanes, t_max: f32) -> bool {
        let (mask, [tn, _, _, abs]) = r.triangles(&self.packets[packet], t_max);
        mask != 0 && Lanes::distances(mask, tn, abs, t_max).0 != 0
    }

    #[inline(always)]
    fn leaf_occludes(&self, leaf: u32, r: &Lanes, t_max: f32) -> bool {
        if leaf & SPHERES == 0 {
            return self.packet_occludes((leaf & !LEAF) as usize, r, t_max);
        }
        let l = self.sphere_leaves[(leaf & !(LEAF | SPHERES)) as usize];
        (l.packet != EMPTY && self.packet_occludes(l.packet as usize, r, t_max))
            || self.spheres[l.start as usize..l.end as usize]
                .iter()
                .any(|(s, _)| s.intersect(r.o3, r.d3, t_max).is_some())
    }

    /// Checks the tree's invariants against `shapes`: every primitive in exactly one leaf, every
    /// box enclosing what lies below it, the depth as recorded and within [`MAX_DEPTH`].
    pub fn check(&self, shapes: &[Shape]) -> Result<(), String> {
        let mut seen = vec![0u32; shapes.len()];
        let mut max_depth = 0;
        if self.root != EMPTY {
            let all = (Vec3::splat(f32::NEG_INFINITY), Vec3::splat(f32::INFINITY));
            let mut stack = vec![(self.root, all, 0usize)];
            while let Some((r, (lo, hi), depth)) = stack.pop() {
                let inside = |(a, b): (Vec3, Vec3)| a.cmpge(lo).all() && b.cmple(hi).all();
                if r & LEAF == 0 {
                    let depth = depth + 1;
                    max_depth = max_depth.max(depth);
                    let n = self
                        .nodes
                        .get(r as usize)
                        .ok_or("node index out of range")?;
                    for i in 0..WIDTH {
                        let b = n.child_box(i);
                        if n.child[i] == EMPTY {
                            continue;
                        }
                        if !inside(b) {
                            return Err(format!("node {r}: child {i}'s box leaves its parent's"));
                        }
                        stack.push((n.child[i], b, depth));
                    }
                    continue;
                }
                let mut prims: Vec<u32> = Vec::new();
                let packet = if r & SPHERES == 0 {
                    r & !LEAF
                } else {
                    let l = self
                        .sphere_leaves
                        .get((r & !(LEAF | SPHERES)) as usize)
                        .ok_or("sphere leaf out of range")?;
                    prims.extend(
                        self.spheres[l.start as usize..l.end as usize]
                            .iter()
                            .map(|s| s.1),
                    );
                    l.packet
                };
                if packet != EMPTY {
                    let p = self
                        .packets
                        .get(packet as usize)
                        .ok_or("packet out of range")?;
                    prims.extend(p.prim.iter().copied().filter(|&i| i != EMPTY));
                }
                for i in prims {
                    let s = shapes.get(i as usize).ok_or("primitive out of range")?;
                    let (a, b) = s.bounds();
                    if !inside((a, b)) {
                        return Err(format!("primitive {i} lies outside its leaf's box"));
                    }
                    seen[i as usize] += 1;
                }
            }
        }
        if let Some(i) = seen.iter().position(|&n| n != 1) {
            return Err(format!("primitive {i} is in {} leaves", seen[i]));
        }
        if max_depth != self.depth || self.depth > MAX_DEPTH {
            return Err(format!(
                "depth {max_depth}, recorded {}, limit {MAX_DEPTH}",
                self.depth
            ));
        }
        Ok(())
    }
}

/// The nodes of `bvh2`, every parent before its children (without recursion: a binary BVH
/// may be a chain).
fn top_down(bvh2: &Bvh2) -> Vec<usize> {
    let mut order = Vec::with_capacity(bvh2.nodes.len());
    let mut stack = vec![0usize];
    while let Some(n) = stack.pop() {
        order.push(n);
        let node = &bvh2.nodes[n];
        if !node.is_leaf() {
            let l = node.first_index as usize;
            stack.push(l);
            stack.push(l + 1);
        }
    }
    order
}

/// What a subtree holds: primitives, and of them spheres.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Count {
    prims: u32,
    spheres: u32,
}

impl Count {
    /// The cost of these primitives as one leaf per unit of its box's area (one packet for
    /// the triangles, a test per sphere); ∞ for more than [`LEAF_SIZE`].
    fn leaf_cost(self) -> f32 {
        if self.prims as usize > LEAF_SIZE {
            return f32::INFINITY;
        }
        let packet = if self.prims > self.spheres {
            LEAF_COST
        } else {
            0.0
        };
        packet + self.spheres as f32 * SPHERE_COST
    }
}

/// Primitives below every node of `bvh2` (its primitive indices into `shapes`).
fn subtree_counts(bvh2: &Bvh2, shapes: &[Shape]) -> Vec<Count> {
    let order = top_down(bvh2);
    let mut counts = vec![Count::default(); bvh2.nodes.len()];
    for &n in order.iter().rev() {
        let node = &bvh2.nodes[n];
        counts[n] = if node.is_leaf() {
            let first = node.first_index as usize;
            let prims = &bvh2.primitive_indices[first..first + node.prim_count as usize];
            Count {
                prims: node.prim_count,
                spheres: prims
                    .iter()
                    .filter(|&&i| matches!(shapes[i as usize], Shape::Sphere(_)))
                    .count() as u32,
            }
        } else {
            let l = node.first_index as usize;
            Count {
                prims: counts[l].prims + counts[l + 1].prims,
                spheres: counts[l].spheres + counts[l + 1].spheres,
            }
        };
    }
    counts
}

/// How the collapse represents one binary subtree, from [`plan`].
#[derive(Clone, Copy, Debug)]
struct Plan {
    /// As one entry of its parent: a leaf (else a wide node).
    leaf: bool,
    /// As a wide node: the slots its left binary child's subtree takes (the right one's take
    /// the rest of the [`WIDTH`]).
    node_left: u8,
    /// Spread over at most `i` slots (index `i − 1`): 0 as one entry, else the slots of its
    /// left binary child (the right one's take the rest).
    spread_left: [u8; WIDTH],
}

/// The SAH-optimal collapse of every subtree of `bvh2`: for binary node m with box area A,
/// `one(m) = min(A · leaf cost` (at most [`LEAF_SIZE`] primitives), `A · NODE_COST +
/// min_j spread(l, j) + spread(r, W − j))` and `spread(m, i) = min(one(m),
/// min_j spread(l, j) + spread(r, i − j))`, bottom up (`W` = [`WIDTH`]); with `spread` (the
/// least cost of every subtree in at most 1…W slots).
fn plan(bvh2: &Bvh2, counts: &[Count]) -> (Vec<Plan>, Vec<[f32; WIDTH]>) {
    let n = bvh2.nodes.len();
    let mut plans = vec![
        Plan {
            leaf: true,
            node_left: 0,
            spread_left: [0; WIDTH],
        };
        n
    ];
    // spread[m][i − 1]: the least cost of m's subtree in at most i slots.
    let mut spread = vec![[0f32; WIDTH]; n];
    for &m in top_down(bvh2).iter().rev() {
        let node = &bvh2.nodes[m];
        let area = node.aabb().half_area();
        let as_leaf = area * counts[m].leaf_cost();
        if node.is_leaf() {
            spread[m] = [as_leaf; WIDTH];
            continue;
        }
        let (l, r) = (node.first_index as usize, node.first_index as usize + 1);
        // The first split unless a later one is cheaper (also where costs overflow to ∞).
        let best_split = |slots: usize| {
            let cost = |j: usize| (spread[l][j - 1] + spread[r][slots - j - 1], j as u8);
            (2..slots)
                .map(cost)
                .fold(cost(1), |a, b| if b.0 < a.0 { b } else { a })
        };
        let (children, node_left) = best_split(WIDTH);
        let as_node = area * NODE_COST + children;
        let plan = &mut plans[m];
        plan.leaf = counts[m].prims as usize <= LEAF_SIZE && as_leaf <= as_node;
        plan.node_left = node_left;
        let one = as_leaf.min(as_node);
        let mut costs = [one; WIDTH];
        for slots in 2..=WIDTH {
            let (split, left) = best_split(slots);
            if split < one {
                costs[slots - 1] = split;
                plan.spread_left[slots - 1] = left;
            }
        }
        spread[m] = costs;
    }
    (plans, spread)
}

struct Collapse<'a> {
    bvh2: &'a Bvh2,
    shapes: &'a [Shape],
    plan: &'a [Plan],
    out: &'a mut WideBvh,
}

impl Collapse<'_> {
    /// The entries that binary node `m`'s subtree takes when spread over at most `slots`.
    fn spread(&self, m: usize, slots: usize, out: &mut Vec<usize>) {
        let left = self.plan[m].spread_left[slots - 1] as usize;
        if left == 0 {
            out.push(m);
        } else {
            let l = self.bvh2.nodes[m].first_index as usize;
            self.spread(l, left, out);
            self.spread(l + 1, slots - left, out);
        }
    }

    /// The reference to the wide subtree of binary node `n`, whose inner nodes start at
    /// level `level`; None if it would pass [`MAX_DEPTH`].
    fn subtree(&mut self, n: usize, level: usize) -> Option<u32> {
        if self.plan[n].leaf {
            return Some(self.leaf(n));
        }
        if level > MAX_DEPTH {
            return None;
        }
        self.out.depth = self.out.depth.max(level);
        let nodes = &self.bvh2.nodes;
        let first = nodes[n].first_index as usize;
        let left = self.plan[n].node_left as usize;
        let mut children = Vec::with_capacity(WIDTH);
        self.spread(first, left, &mut children);
        self.spread(first + 1, WIDTH - left, &mut children);
        let index = self.out.nodes.len();
        self.out.nodes.push(Node {
            bounds: [
                F8::INFINITY,
                F8::INFINITY,
                F8::INFINITY,
                F8::NEG_INFINITY,
                F8::NEG_INFINITY,
                F8::NEG_INFINITY,
            ],
            child: [EMPTY; WIDTH],
        });
        for (i, &c) in children.iter().enumerate() {
            let r = self.subtree(c, level + 1)?;
            let b = nodes[c].aabb();
            let node = &mut self.out.nodes[index];
            for k in 0..3 {
                node.bounds[k] = node.bounds[k].with(i, b.min[k]);
                node.bounds[3 + k] = node.bounds[3 + k].with(i, b.max[k]);
            }
            node.child[i] = r;
        }
        Some(index as u32)
    }

    /// A leaf of the (at most [`LEAF_SIZE`]) primitives below binary node `n`.
    fn leaf(&mut self, n: usize) -> u32 {
        let nodes = &self.bvh2.nodes;
        let mut prims = Vec::with_capacity(LEAF_SIZE);
        let mut stack = vec![n];
        while let Some(m) = stack.pop() {
            let node = &nodes[m];
            if node.is_leaf() {
                let first = node.first_index as usize;
                prims.extend_from_slice(
                    &self.bvh2.primitive_indices[first..first + node.prim_count as usize],
                );
            } else {
                let l = node.first_index as usize;
                stack.push(l + 1);
                stack.push(l);
            }
        }
        let mut packet: Option<Packet> = None;
        let sphere_start = self.out.spheres.len() as u32;
        for (lane, &i) in prims.iter().enumerate() {
            match &self.shapes[i as usize] {
                Shape::Triangle(t) => {
                    let p = packet.get_or_insert(Packet {
                        p0: [F8::ZERO; 3],
                        e1: [F8::ZERO; 3],
                        e2: [F8::ZERO; 3],
                        n: [F8::ZERO; 3],
                        prim: [EMPTY; LANES],
                    });
                    // The operands `Triangle::intersect` passes to its test.
                    let ((e1, e2), n) = (t.edges(), t.cross());
                    for k in 0..3 {
                        p.p0[k] = p.p0[k].with(lane, t.p[0][k]);
                        p.e1[k] = p.e1[k].with(lane, e1[k]);
                        p.e2[k] = p.e2[k].with(lane, e2[k]);
                        p.n[k] = p.n[k].with(lane, n[k]);
                    }
                    p.prim[lane] = i;
                }
                Shape::Sphere(s) => self.out.spheres.push((*s, i)),
            }
        }
        let packet = packet.map_or(EMPTY, |p| {
            self.out.packets.push(p);
            (self.out.packets.len() - 1) as u32
        });
        let sphere_end = self.out.spheres.len() as u32;
        if sphere_end == sphere_start {
            return LEAF | packet;
        }
        self.out.sphere_leaves.push(SphereLeaf {
            start: sphere_start,
            end: sphere_end,
            packet,
        });
        LEAF | SPHERES | (self.out.sphere_leaves.len() - 1) as u32
    }
}

#[cfg(test)]
mod tests {
    //! The collapse is the SAH-optimal one of its binary tree: its planned cost equals an
    //! exhaustive search over every way of collapsing (every choice of leaf or node, every cut
    //! of a node's subtree into its two to eight children), and the tree it builds costs what
    //! was planned. Deterministic (fixed seeds).
    use super::*;
    use crate::shape::Triangle;
    use obvhs::aabb::Aabb;

    /// Every way to cover binary node `m`'s subtree by at most `k` entries.
    fn cuts(bvh2: &Bvh2, m: usize, k: usize) -> Vec<Vec<usize>> {
        let mut all = vec![vec![m]];
        let node = &bvh2.nodes[m];
        if !node.is_leaf() && k >= 2 {
            let l = node.first_index as usize;
            for a in cuts(bvh2, l, k - 1) {
                for b in cuts(bvh2, l + 1, k - a.len()) {
                    all.push([a.clone(), b].concat());
                }
            }
        }
        all
    }

    /// The least cost of `m` as one entry, by trying every collapse.
    fn exhaustive(bvh2: &Bvh2, counts: &[Count], m: usize) -> f32 {
        let node = &bvh2.nodes[m];
        let area = node.aabb().half_area();
        let mut best = area * counts[m].leaf_cost();
        if !node.is_leaf() {
            let l = node.first_index as usize;
            for a in cuts(bvh2, l, WIDTH - 1) {
                for b in cuts(bvh2, l + 1, WIDTH - a.len()) {
                    let c: f32 = a
                        .iter()
                        .chain(&b)
                        .map(|&e| exhaustive(bvh2, counts, e))
                        .sum();
                    best = best.min(area * NODE_COST + c);
                }
            }
        }
        best
    }

    /// The SAH cost of the built tree: every node's box (the root's: its children's union)
    /// times `NODE_COST`, every leaf's box times its `leaf_cost`.
    fn built_cost(w: &WideBvh) -> f32 {
        let area = |lo: Vec3, hi: Vec3| {
            let e = hi - lo;
            e.x * e.y + e.y * e.z + e.z * e.x
        };
        let mut cost = 0.0;
        let mut stack = vec![(w.root, None)];
        while let Some((r, bounds)) = stack.pop() {
            if r & LEAF != 0 {
                let (lo, hi) = bounds.expect("a leaf below a node");
                let (packet, spheres) = if r & SPHERES == 0 {
                    (r & !LEAF, 0)
                } else {
                    let l = w.sphere_leaves[(r & !(LEAF | SPHERES)) as usize];
                    (l.packet, l.end - l.start)
                };
                let triangles = if packet == EMPTY {
                    0
                } else {
                    w.packets[packet as usize]
                        .prim
                        .iter()
                        .filter(|&&p| p != EMPTY)
                        .count() as u32
                };
                let count = Count {
                    prims: triangles + spheres,
                    spheres,
                };
                cost += area(lo, hi) * count.leaf_cost();
                continue;
            }
            let n = &w.nodes[r as usize];
            let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            for i in 0..WIDTH {
                if n.child[i] == EMPTY {
                    continue;
                }
                let b = n.child_box(i);
                (lo, hi) = (lo.min(b.0), hi.max(b.1));
                stack.push((n.child[i], Some(b)));
            }
            let (lo, hi) = bounds.unwrap_or((lo, hi));
            cost += area(lo, hi) * NODE_COST;
        }
        cost
    }

    /// Boxes whose areas overflow to ∞ make every cost ∞: the collapse still builds a valid
    /// tree (leaves of at most eight, every primitive once) that agrees with the scalar test.
    #[test]
    fn costs_that_overflow_still_collapse() {
        let shapes: Vec<Shape> = (0..40)
            .map(|i| {
                let x = (i as f32 - 20.0) * 8e36;
                let p = Vec3::new(x, -3e38, 0.0);
                Shape::Triangle(Triangle::new(
                    p,
                    p + Vec3::new(1e36, 3e38, 0.0),
                    p + Vec3::new(2e36, 0.0, 3e38),
                ))
            })
            .collect();
        let w = crate::bvh_build::build(&shapes);
        w.check(&shapes).unwrap();
        // (The intersection arithmetic overflows at these magnitudes; the tree must agree
        // with the scalar test of every triangle all the same.)
        for i in 0..40 {
            let o = Vec3::new((i as f32 - 20.0) * 8e36 + 5e35, -1e37, -1e38);
            let d = Vec3::new(0.0, 0.0, 1.0);
            let brute = shapes
                .iter()
                .enumerate()
                .filter_map(|(k, s)| match s {
                    Shape::Triangle(t) => t.intersect(o, d, f32::MAX).map(|h| (h.0, k as u32)),
                    Shape::Sphere(_) => None,
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let hit = w.closest(o, d, f32::MAX).map(|h| (h.t, h.prim));
            assert_eq!(hit, brute, "ray {i}");
        }
    }

    #[test]
    fn the_collapse_is_the_cheapest_of_its_binary_tree() {
        let mut state = 0x9e3779b97f4a7c15u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        for case in 0..60 {
            let n = 5 + case % 12;
            // Every third case has spheres among its triangles (leaves that cost a test each).
            let shapes: Vec<Shape> = (0..n)
                .map(|k| {
                    let c = Vec3::new(rnd(), rnd(), rnd()) * 10.0;
                    let s = 0.2 + 2.0 * rnd();
                    if case % 3 == 0 && k % 3 == 1 {
                        return Shape::Sphere(Sphere {
                            center: c,
                            radius: s,
                            inward: false,
                        });
                    }
                    let mut p = || c + Vec3::new(rnd(), rnd(), rnd()) * s;
                    Shape::Triangle(Triangle::new(p(), p(), p()))
                })
                .collect();
            let aabbs: Vec<Aabb> = shapes
                .iter()
                .map(|s| {
                    let (lo, hi) = s.bounds();
                    Aabb::new(lo.into(), hi.into())
                })
                .collect();
            let bvh2 = crate::bvh_build::build_bvh2(&aabbs, 48);
            let counts = subtree_counts(&bvh2, &shapes);
            let (_, spread) = plan(&bvh2, &counts);
            let planned = spread[0][0];
            let best = exhaustive(&bvh2, &counts, 0);
            assert!(
                (planned - best).abs() <= 1e-4 * best,
                "case {case} ({n} triangles): planned {planned}, exhaustive {best}"
            );
            let w = WideBvh::collapse(&bvh2, &shapes).unwrap();
            w.check(&shapes).unwrap();
            if w.root & LEAF == 0 {
                let built = built_cost(&w);
                assert!(
                    (built - planned).abs() <= 1e-3 * planned,
                    "case {case}: built {built}, planned {planned}"
                );
            }
        }
    }
}
