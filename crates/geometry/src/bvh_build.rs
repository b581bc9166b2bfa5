//! The BVH build: a top-down binned-SAH binary BVH (with an object-median split wherever the
//! centroids give SAH nothing to split, or the tree grows deep), refined by obvhs's reinsertion
//! optimiser and collapsed into the eight-wide tree rays traverse ([`crate::wide_bvh`]).
//!
//! obvhs's own builder (PLOC) merges mutual nearest neighbours; on coincident or nested boxes
//! every candidate costs the same, few pairs agree per pass and the build degenerates into a
//! chain: quadratic time and a depth beyond the traversal stack. A top-down build with median
//! splits is `O(n log n)` and its depth `O(log n)` for any input. Reinsertion can still chain
//! nested boxes, so a result deeper than the traversal stack allows is replaced by the tree
//! before reinsertion, and that, if still too deep, by a pure median-split tree.

use crate::shape::Shape;
use crate::wide_bvh::WideBvh;
use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;

/// SAH bins per axis.
const BINS: usize = 16;
/// Below this depth SAH splits; deeper, object-median splits bound the depth to
/// `SAH_DEPTH + log2(n)`.
const SAH_DEPTH: usize = 48;
/// Share of nodes the reinsertion optimiser revisits (obvhs's slow preset: 0.2).
const REINSERTION_RATIO: f32 = 0.2;

/// Builds the eight-wide BVH over `shapes`.
pub fn build(shapes: &[Shape]) -> WideBvh {
    if shapes.is_empty() {
        return WideBvh::collapse(&Bvh2::default(), shapes).expect("an empty tree");
    }
    let aabbs: Vec<Aabb> = shapes
        .iter()
        .map(|s| {
            let (lo, hi) = s.bounds();
            Aabb::new(Vec3A::from(lo), Vec3A::from(hi))
        })
        .collect();
    let bvh2 = build_bvh2(&aabbs, SAH_DEPTH);
    let mut refined = bvh2.clone();
    ReinsertionOptimizer::default().run(&mut refined, REINSERTION_RATIO, None);
    WideBvh::collapse(&refined, shapes)
        .or_else(|| WideBvh::collapse(&bvh2, shapes))
        // Median splits only: binary depth ≤ log2(n) + 1, so within the stack for any n < 2^40.
        .or_else(|| WideBvh::collapse(&build_bvh2(&aabbs, 0), shapes))
        .expect("a median-split tree is shallow")
}

/// The top-down build, with SAH splits down to `sah_depth` and median splits below. Children
/// are stored side by side, left at an odd index, after their parent, as obvhs expects.
pub fn build_bvh2(aabbs: &[Aabb], sah_depth: usize) -> Bvh2 {
    assert!(!aabbs.is_empty());
    let centers: Vec<Vec3A> = aabbs.iter().map(Aabb::center).collect();
    let mut indices: Vec<u32> = (0..aabbs.len() as u32).collect();
    let mut nodes = vec![Bvh2Node::new(Aabb::empty(), 0, 0)];
    // (node, first, end, depth)
    let mut stack = vec![(0usize, 0usize, aabbs.len(), 1usize)];
    let mut max_depth = 1;
    while let Some((node, start, end, depth)) = stack.pop() {
        max_depth = max_depth.max(depth);
        let range = &mut indices[start..end];
        let mut bounds = Aabb::empty();
        let mut cbounds = Aabb::empty();
        for &i in range.iter() {
            bounds = bounds.union(&aabbs[i as usize]);
            cbounds.extend(centers[i as usize]);
        }
        if range.len() == 1 {
            nodes[node] = Bvh2Node::new(bounds, 1, start as u32);
            continue;
        }
        let mid = if depth < sah_depth {
            sah_split(range, aabbs, &centers, &cbounds)
        } else {
            None
        }
        .unwrap_or_else(|| median_split(range, &centers, &cbounds));
        let left = nodes.len();
        nodes.push(Bvh2Node::new(Aabb::empty(), 0, 0));
        nodes.push(Bvh2Node::new(Aabb::empty(), 0, 0));
        nodes[node] = Bvh2Node::new(bounds, 0, left as u32);
        stack.push((left, start, start + mid, depth + 1));
        stack.push((left + 1, start + mid, end, depth + 1));
    }
    Bvh2 {
        nodes,
        primitive_indices: indices,
        children_are_ordered_after_parents: true,
        max_depth: max_depth.max(obvhs::bvh2::DEFAULT_MAX_STACK_DEPTH),
        ..Default::default()
    }
}

/// The best binned-SAH split of `range` (partitioned in place), as the size of the left part;
/// None where the centroids do not spread or no split beats a leaf-like split.
fn sah_split(
    range: &mut [u32],
    aabbs: &[Aabb],
    centers: &[Vec3A],
    cbounds: &Aabb,
) -> Option<usize> {
    let extent = cbounds.diagonal();
    let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, bin boundary)
    for axis in 0..3 {
        let (lo, ext) = (cbounds.min[axis], extent[axis]);
        if !(ext.is_finite() && ext > 0.0) {
            continue;
        }
        let scale = BINS as f32 / ext;
        let bin_of = |c: f32| (((c - lo) * scale) as usize).min(BINS - 1);
        let mut counts = [0usize; BINS];
        let mut boxes = [Aabb::empty(); BINS];
        for &i in range.iter() {
            let b = bin_of(centers[i as usize][axis]);
            counts[b] += 1;
            boxes[b] = boxes[b].union(&aabbs[i as usize]);
        }
        // Sweep from the right: areas and counts of bins k.. .
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0usize; BINS];
        let (mut acc, mut cnt) = (Aabb::empty(), 0);
        for k in (1..BINS).rev() {
            acc = acc.union(&boxes[k]);
            cnt += counts[k];
            right_area[k] = acc.half_area();
            right_count[k] = cnt;
        }
        let (mut acc, mut cnt) = (Aabb::empty(), 0);
        for k in 1..BINS {
            acc = acc.union(&boxes[k - 1]);
            cnt += counts[k - 1];
            if cnt == 0 || right_count[k] == 0 {
                continue;
            }
            let cost = acc.half_area() * cnt as f32 + right_area[k] * right_count[k] as f32;
            if cost.is_finite() && best.is_none_or(|b| cost < b.0) {
                best = Some((cost, axis, k));
            }
        }
    }
    let (_, axis, k) = best?;
    let (lo, ext) = (cbounds.min[axis], extent[axis]);
    let scale = BINS as f32 / ext;
    let mid = partition(range, |i| {
        ((((centers[i as usize][axis] - lo) * scale) as usize).min(BINS - 1)) < k
    });
    (mid > 0 && mid < range.len()).then_some(mid)
}

/// Splits `range` at its middle by centroid along the widest centroid axis (by index where
/// the centroids coincide): both halves are never empty, so the depth stays logarithmic.
fn median_split(range: &mut [u32], centers: &[Vec3A], cbounds: &Aabb) -> usize {
    let axis = cbounds.largest_axis();
    let mid = range.len() / 2;
    range.select_nth_unstable_by(mid, |&a, &b| {
        centers[a as usize][axis]
            .total_cmp(&centers[b as usize][axis])
            .then(a.cmp(&b))
    });
    mid
}

/// Moves the elements for which `left` holds to the front; returns how many there are.
fn partition(v: &mut [u32], left: impl Fn(u32) -> bool) -> usize {
    let mut i = 0;
    for j in 0..v.len() {
        if left(v[j]) {
            v.swap(i, j);
            i += 1;
        }
    }
    i
}
