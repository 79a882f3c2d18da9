//! Node-to-point incidence: the transpose of the material points' supports.
//!
//! The explicit step sums point contributions into nodes (Algorithm 2 steps 7 and 9: the lumped
//! mass, the internal forces, the stable step's row sums). Written as a scatter over points that
//! is serial; scattered by several threads it races or, with per-thread buffers, sums in an order
//! that depends on the thread count. Written as a gather over nodes it is parallel and
//! deterministic: node `a` visits the `(point, slot)` pairs whose support holds it in increasing
//! point order, which is the order in which a serial scatter over points adds to it. The gather
//! therefore gives the serial scatter's bits on any number of threads.
//!
//! A gather alone reads the points' data in node order, far apart in memory: at 1e5 points it was
//! 1.2x slower than the serial scatter on 2 threads. [`sum_over_points`] therefore scatters in
//! parallel, each thread its own contiguous range of points into its own buffer, and gathers only
//! the nodes that several ranges share (a thin band at each range's end); a node that one range
//! holds alone has that range's sum, which is the serial sum.
//!
//! The incidence depends only on the supports' node lists, which change where a point is
//! remapped or widened ([`crate::integrator::Model`] rebuilds it then), not on the shape
//! functions' values, which change every step.

use rayon::prelude::*;

/// For every node, the `(point, slot)` pairs of the supports that hold it, in increasing point
/// order; `slot` indexes the point's `ids`, `n` and `grad`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Incidence {
    start: Vec<usize>,
    pairs: Vec<[u32; 2]>,
}

impl Incidence {
    /// The incidence of `supports` (every point's node ids, in point order) over `nodes` nodes.
    ///
    /// Panics if a support names a node `>= nodes`.
    pub fn build<'a>(nodes: usize, supports: impl Iterator<Item = &'a [u32]> + Clone) -> Self {
        let mut start = vec![0usize; nodes + 1];
        for ids in supports.clone() {
            for &a in ids {
                start[a as usize + 1] += 1;
            }
        }
        for a in 0..nodes {
            start[a + 1] += start[a];
        }
        let mut fill = start[..nodes].to_vec();
        let mut pairs = vec![[0u32; 2]; start[nodes]];
        for (p, ids) in supports.enumerate() {
            for (k, &a) in ids.iter().enumerate() {
                let f = &mut fill[a as usize];
                pairs[*f] = [p as u32, k as u32];
                *f += 1;
            }
        }
        Self { start, pairs }
    }

    /// The `(point, slot)` pairs that hold node `a`, in increasing point order.
    #[inline]
    pub fn of(&self, a: usize) -> &[[u32; 2]] {
        &self.pairs[self.start[a]..self.start[a + 1]]
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// Number of `(point, node)` pairs, the sum of the supports' sizes.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether no support holds any node.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }
}

/// Sums per-point contributions into nodes, in increasing point order as a serial loop over
/// points adds them, with the same bits on any number of threads.
///
/// - `scatter(p, sums)` is the serial loop's body for point `p`: it adds the point's
///   contributions to `sums` (indexed by node) and returns the point's terms, kept in `terms[p]`.
/// - `add(p, k, terms, sum)` adds the contribution of slot `k` of point `p` (its support's `k`-th
///   node) to that node's `sum`, with the same operations as `scatter`.
/// - `bufs` is scratch kept between calls.
///
/// Each thread scatters a contiguous range of points into its own buffer; a node that one range
/// holds alone takes that range's sum, and a node that several share is summed again from
/// `terms` in point order. Serially (see [`parallel`]) it is the scatter alone, and `inc` is not
/// read.
pub fn sum_over_points<T, P, Sc, A>(
    inc: &Incidence,
    terms: &mut [P],
    out: &mut [T],
    bufs: &mut Vec<Vec<T>>,
    scatter: Sc,
    add: A,
) where
    T: Copy + Default + Send + Sync,
    P: Send + Sync,
    Sc: Fn(usize, &mut [T]) -> P + Sync,
    A: Fn(usize, usize, &P, &mut T) + Sync,
{
    let points = terms.len();
    if !parallel(points) {
        // The serial scatter itself: below a few thousand points waking a second thread costs
        // more than it saves.
        out.iter_mut().for_each(|o| *o = T::default());
        for (p, t) in terms.iter_mut().enumerate() {
            *t = scatter(p, out);
        }
        return;
    }
    assert_eq!(inc.nodes(), out.len(), "sum_over_points: the incidence is of another node count");
    let chunk = points.div_ceil(rayon::current_num_threads()).max(MIN_RANGE);
    let ranges = points.div_ceil(chunk);
    bufs.resize_with(ranges, Vec::new);
    bufs.par_iter_mut().zip(terms.par_chunks_mut(chunk)).enumerate().for_each(|(c, (buf, terms))| {
        buf.clear();
        buf.resize(out.len(), T::default());
        for (i, t) in terms.iter_mut().enumerate() {
            *t = scatter(c * chunk + i, buf);
        }
    });
    let (bufs, terms) = (&*bufs, &*terms);
    out.par_iter_mut().with_min_len(MIN_RANGE).enumerate().for_each(|(a, o)| {
        let pairs = inc.of(a);
        let (Some(first), Some(last)) = (pairs.first(), pairs.last()) else {
            *o = T::default();
            return;
        };
        let c = first[0] as usize / chunk;
        if c == last[0] as usize / chunk {
            *o = bufs[c][a];
        } else {
            let mut sum = T::default();
            for &[p, k] in pairs {
                add(p as usize, k as usize, &terms[p as usize], &mut sum);
            }
            *o = sum;
        }
    });
}

/// Whether [`sum_over_points`] sums `points` points in parallel (and so reads the incidence):
/// on more than one thread and from [`PARALLEL_MIN`] points.
pub fn parallel(points: usize) -> bool {
    points >= PARALLEL_MIN && rayon::current_num_threads() > 1
}

/// The fewest points (and nodes) a thread takes.
const MIN_RANGE: usize = 256;
/// Fewer points than this are summed serially.
pub const PARALLEL_MIN: usize = 2048;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_transpose_lists_each_node_in_point_order() {
        let supports: Vec<Vec<u32>> = vec![vec![2, 0, 1], vec![1, 3], vec![0, 3, 2]];
        let inc = Incidence::build(5, supports.iter().map(|v| v.as_slice()));
        assert_eq!(inc.nodes(), 5);
        assert_eq!(inc.len(), 8);
        assert_eq!(inc.of(0), &[[0, 1], [2, 0]]);
        assert_eq!(inc.of(1), &[[0, 2], [1, 0]]);
        assert_eq!(inc.of(2), &[[0, 0], [2, 2]]);
        assert_eq!(inc.of(3), &[[1, 1], [2, 1]]);
        assert!(inc.of(4).is_empty());
        // The parallel sums equal the serial scatter's bits on any number of threads, with
        // enough points for several ranges and nodes shared between them.
        let np = 3 * PARALLEL_MIN;
        let supports: Vec<Vec<u32>> =
            (0..np).map(|p| (0..7).map(|k| ((p / 3 + 11 * k) % 500) as u32).collect()).collect();
        let inc = Incidence::build(500, supports.iter().map(|v| v.as_slice()));
        let c = |p: usize, k: usize| 0.1 * (p as f64 + 1.0) / (k as f64 + 3.0);
        let mut serial = vec![0.0f64; 500];
        for (p, ids) in supports.iter().enumerate() {
            for (k, &a) in ids.iter().enumerate() {
                serial[a as usize] += c(p, k);
            }
        }
        for threads in 1..=4 {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut out = vec![0.0f64; 500];
            let mut terms = vec![(); np];
            pool.install(|| {
                sum_over_points(
                    &inc,
                    &mut terms,
                    &mut out,
                    &mut Vec::new(),
                    |p, sums: &mut [f64]| {
                        for (k, &a) in supports[p].iter().enumerate() {
                            sums[a as usize] += c(p, k);
                        }
                    },
                    |p, k, _, s| *s += c(p, k),
                )
            });
            assert!(out.iter().zip(&serial).all(|(a, b)| a.to_bits() == b.to_bits()), "{threads} threads");
        }
    }
}
