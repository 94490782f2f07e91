//! The `k` nearest neighbours of every point of a cloud, through a small k-d tree (balanced,
//! split at the median of the widest axis of each node, leaves of a few points scanned
//! directly): `O(n log n)` to build and about `O(k log n)` per query, where brute force is
//! `O(n²)` in all.
//!
//! Ties are broken by point index, so the neighbourhoods (and with them the whole connectivity
//! of the point-cloud Laplacian) do not depend on the tree's shape or the number of threads.

/// Points per leaf: below this a node's points are scanned rather than split again.
const LEAF: usize = 8;

/// A k-d tree over borrowed points, stored implicitly: the node covering `order[lo..hi]` splits
/// at `mid = lo + (hi − lo)/2` on axis `axes[mid]`, with the points of `order[lo..mid]` on the
/// low side and those of `order[mid + 1..hi]` on the high side.
#[derive(Debug)]
pub(crate) struct KdTree<'a> {
    points: &'a [[f64; 3]],
    order: Vec<u32>,
    axes: Vec<u8>,
}

impl<'a> KdTree<'a> {
    /// Builds the tree of `points` (every coordinate finite: the caller checks).
    pub fn new(points: &'a [[f64; 3]]) -> Self {
        let mut order: Vec<u32> = (0..points.len() as u32).collect();
        let mut axes = vec![0; points.len()];
        build(points, &mut order, &mut axes);
        Self { points, order, axes }
    }

    /// The `k` points nearest to point `query` (itself excluded), nearest first, ties by index,
    /// with their squared distances. Fewer than `k` where the cloud has fewer other points.
    pub fn nearest(&self, query: u32, k: usize) -> Vec<(f64, u32)> {
        let mut best = Nearest { k, found: Vec::with_capacity(k + 1) };
        if k > 0 {
            self.search(0, self.order.len(), query, &mut best);
        }
        best.found
    }

    fn search(&self, lo: usize, hi: usize, query: u32, best: &mut Nearest) {
        let at = self.points[query as usize];
        let squared_distance = |j: u32| {
            let p = self.points[j as usize];
            (0..3).map(|c| (p[c] - at[c]) * (p[c] - at[c])).sum::<f64>()
        };
        if hi - lo <= LEAF {
            for &j in &self.order[lo..hi] {
                if j != query {
                    best.offer(squared_distance(j), j);
                }
            }
            return;
        }
        let mid = lo + (hi - lo) / 2;
        let split = self.order[mid];
        if split != query {
            best.offer(squared_distance(split), split);
        }
        let axis = self.axes[mid] as usize;
        let offset = at[axis] - self.points[split as usize][axis];
        let (near, far) =
            if offset < 0.0 { ((lo, mid), (mid + 1, hi)) } else { ((mid + 1, hi), (lo, mid)) };
        self.search(near.0, near.1, query, best);
        // Every point on the far side is at least |offset| away. `<=` rather than `<`: a
        // point at exactly the current worst distance may still win its tie by index.
        if offset * offset <= best.worst() {
            self.search(far.0, far.1, query, best);
        }
    }
}

/// Splits `order` (and the matching `axes`) recursively, as [`KdTree`] describes.
fn build(points: &[[f64; 3]], order: &mut [u32], axes: &mut [u8]) {
    if order.len() <= LEAF {
        return;
    }
    let (mut low, mut high) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &j in order.iter() {
        for c in 0..3 {
            low[c] = low[c].min(points[j as usize][c]);
            high[c] = high[c].max(points[j as usize][c]);
        }
    }
    let axis =
        (0..3).max_by(|&a, &b| (high[a] - low[a]).total_cmp(&(high[b] - low[b]))).unwrap_or(0);
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| {
        points[a as usize][axis].total_cmp(&points[b as usize][axis]).then(a.cmp(&b))
    });
    axes[mid] = axis as u8;
    let (order_low, order_rest) = order.split_at_mut(mid);
    let (axes_low, axes_rest) = axes.split_at_mut(mid);
    build(points, order_low, axes_low);
    build(points, &mut order_rest[1..], &mut axes_rest[1..]);
}

/// The best candidates so far, sorted by `(squared distance, index)`, at most `k`.
struct Nearest {
    k: usize,
    found: Vec<(f64, u32)>,
}

impl Nearest {
    fn worst(&self) -> f64 {
        if self.found.len() < self.k { f64::INFINITY } else { self.found[self.k - 1].0 }
    }

    fn offer(&mut self, squared_distance: f64, j: u32) {
        let candidate = (squared_distance, j);
        let before = |a: &(f64, u32), b: &(f64, u32)| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
        if self.found.len() == self.k && !before(&candidate, &self.found[self.k - 1]) {
            return;
        }
        let position = self.found.partition_point(|existing| before(existing, &candidate));
        self.found.insert(position, candidate);
        self.found.truncate(self.k);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seeded points with many exact ties (a coarse lattice plus a few random points).
    fn cloud() -> Vec<[f64; 3]> {
        let mut state: u64 = 7;
        let mut unit = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut points = Vec::new();
        for i in 0..6 {
            for j in 0..5 {
                for l in 0..4 {
                    points.push([i as f64, j as f64, l as f64]);
                }
            }
        }
        for _ in 0..200 {
            points.push([6.0 * unit(), 5.0 * unit(), 4.0 * unit()]);
        }
        points
    }

    #[test]
    fn nearest_neighbours_equal_brute_force_including_ties() {
        let points = cloud();
        let tree = KdTree::new(&points);
        for k in [1, 6, 30] {
            for query in 0..points.len() as u32 {
                let mut brute: Vec<(f64, u32)> = (0..points.len() as u32)
                    .filter(|&j| j != query)
                    .map(|j| {
                        let (p, q) = (points[j as usize], points[query as usize]);
                        ((0..3).map(|c| (p[c] - q[c]) * (p[c] - q[c])).sum(), j)
                    })
                    .collect();
                brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                brute.truncate(k);
                assert_eq!(tree.nearest(query, k), brute, "point {query}, k = {k}");
            }
        }
    }

    #[test]
    fn a_cloud_smaller_than_k_gives_every_other_point() {
        let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        let tree = KdTree::new(&points);
        assert_eq!(tree.nearest(0, 5), vec![(1.0, 1), (4.0, 2)]);
        assert!(tree.nearest(0, 0).is_empty());
    }
}
