//! The couplings laid out for passes across neurons: [`CouplingLanes`].
//!
//! Every neuron sums its incoming couplings in its own coupling order,
//! `θ̇_i = ((ω_i + s_i cos θ_i) + w_i1 sin(·)) + w_i2 sin(·) + …`, left to
//! right. Grouped by receiver (CSR), each of those sums is a short loop of its
//! own, two or three terms long in a snake, and the loops' bookkeeping costs
//! more than their arithmetic. Here coupling `k` of every neuron sits in row
//! `k` of a `width × n` table (cell `k·n + i`), so one pass over row `k` adds
//! the `k`-th term of *every* neuron to its running sum: a loop over
//! contiguous memory that the compiler vectorizes, and the sums keep their
//! order. A neuron with fewer than `width` couplings leaves padding cells,
//! which add `−0.0` (the identity of IEEE-754 addition, so the sums keep
//! their bits); the couplings of a neuron with more than `width` follow the
//! table, by receiver and in order ("overflow"), and are added after the
//! table's rows. `width` is chosen to minimise the work: a padding cell costs
//! a lane of a pass, an overflow coupling a scalar iteration.

/// Where each coupling of a network sits in the kernel's per-coupling arrays.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CouplingLanes {
    /// Rows of the table (couplings per neuron held in it).
    pub width: usize,
    /// Columns of the table (neurons).
    pub neurons: usize,
    /// Position of each coupling (in receiver order, as the CSR lists them):
    /// `k·neurons + i` for the `k`-th coupling of neuron `i` if `k < width`,
    /// else in the overflow after the table.
    pub position: Vec<u32>,
    /// Source neuron at each position (a padding cell names its own column).
    pub source: Vec<u32>,
    /// Receiving neuron at each position.
    pub target: Vec<u32>,
    /// Whether each table cell holds a coupling (`false`: padding).
    pub present: Vec<bool>,
    /// Per table row: its sources as runs.
    pub row_sources: Vec<IndexRuns>,
}

/// What an overflow coupling costs against a table cell (a scalar iteration
/// with its bookkeeping against one lane of a vectorized pass).
const OVERFLOW_COST: usize = 4;

impl CouplingLanes {
    /// The lanes of the couplings `offsets[i]..offsets[i + 1]` of each neuron
    /// `i`, coming from `sources`.
    pub fn new(offsets: &[u32], sources: &[u32]) -> Self {
        let neurons = offsets.len().saturating_sub(1);
        let degree = |i: usize| (offsets[i + 1] - offsets[i]) as usize;
        let most = (0..neurons).map(degree).max().unwrap_or(0);
        let cost = |width: usize| {
            let overflow: usize = (0..neurons).map(|i| degree(i).saturating_sub(width)).sum();
            width * neurons + OVERFLOW_COST * overflow
        };
        let width = (0..=most).min_by_key(|&w| cost(w)).unwrap_or(0);
        let cells = width * neurons;
        // Every cell first names its own column, as source and as receiver.
        let columns: Vec<u32> = (0..cells).map(|cell| (cell % neurons.max(1)) as u32).collect();
        let mut lanes = CouplingLanes {
            width,
            neurons,
            position: vec![0; sources.len()],
            source: columns.clone(),
            target: columns,
            present: vec![false; cells],
            row_sources: Vec::new(),
        };
        for i in 0..neurons {
            for (k, e) in (offsets[i] as usize..offsets[i + 1] as usize).enumerate() {
                let at = if k < width {
                    lanes.present[k * neurons + i] = true;
                    lanes.source[k * neurons + i] = sources[e];
                    k * neurons + i
                } else {
                    lanes.source.push(sources[e]);
                    lanes.target.push(i as u32);
                    lanes.source.len() - 1
                };
                lanes.position[e] = at as u32;
            }
        }
        lanes.row_sources = (0..width).map(|k| IndexRuns::new(&lanes.run_sources(k))).collect();
        lanes
    }

    /// The sources of table row `k` as its passes read them. A padding cell
    /// adds nothing whatever it reads, so it reads the source that continues
    /// the run on its left (or, before the row's first coupling, the one on
    /// its right), within the `neurons` columns: fewer, longer runs.
    fn run_sources(&self, k: usize) -> Vec<u32> {
        let n = self.neurons;
        let row = k * n..(k + 1) * n;
        let (mut sources, present) = (self.source[row.clone()].to_vec(), &self.present[row]);
        let first = present.iter().position(|&p| p).unwrap_or(n);
        for i in (0..first.min(n.saturating_sub(1))).rev() {
            sources[i] = sources[i + 1].saturating_sub(1);
        }
        for i in first.max(1)..n {
            if !present[i] && (sources[i - 1] as usize) + 1 < n {
                sources[i] = sources[i - 1] + 1;
            }
        }
        sources
    }

    /// Positions in all: table cells, then overflow couplings.
    pub fn len(&self) -> usize {
        self.source.len()
    }

    /// No positions at all.
    pub fn is_empty(&self) -> bool {
        self.source.is_empty()
    }

    /// Positions of the table's rows.
    pub fn cells(&self) -> usize {
        self.width * self.neurons
    }

    /// The position of coupling `e` (receiver order).
    pub fn of(&self, e: usize) -> usize {
        self.position[e] as usize
    }
}

/// An index map `i ↦ index[i]` as runs of consecutive indices: in a chain
/// most neurons couple to a neighbour and most motoneurons follow their
/// drivers' order, so the runs are long, and a pass over a run reads both
/// sides from contiguous memory (and vectorizes) instead of gathering.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct IndexRuns {
    /// `(at, from, len)`: `index[at + k] = from + k` for `k < len`.
    runs: Vec<(u32, u32, u32)>,
}

impl IndexRuns {
    /// The runs of `index`.
    pub fn new(index: &[u32]) -> Self {
        let mut runs: Vec<(u32, u32, u32)> = Vec::new();
        for (i, &from) in index.iter().enumerate() {
            match runs.last_mut() {
                Some((at, start, len)) if *at + *len == i as u32 && *start + *len == from => *len += 1,
                _ => runs.push((i as u32, from, 1)),
            }
        }
        IndexRuns { runs }
    }

    /// `(at, from, len)` of every run, in order.
    #[inline(always)]
    pub fn iter(&self) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        self.runs.iter().map(|&(at, from, len)| (at as usize, from as usize, len as usize))
    }

    /// How many runs.
    pub fn len(&self) -> usize {
        self.runs.len()
    }

    /// No runs (an empty index).
    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }
}

/// `x` where `present`, else `−0.0`: the term a padding cell adds (nothing).
#[inline(always)]
pub fn term_or_nothing(present: bool, x: f64) -> f64 {
    if present { x } else { -0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Neurons with 2, 2, 0, 5 and 2 couplings: the table holds two per
    /// neuron, the fifth neuron's last three overflow, in order.
    #[test]
    fn couplings_fill_rows_then_overflow_in_order() {
        let offsets = [0, 2, 4, 4, 9, 11];
        let sources: Vec<u32> = (0..11).map(|e| 100 + e).collect();
        let lanes = CouplingLanes::new(&offsets, &sources);
        assert_eq!((lanes.width, lanes.neurons, lanes.cells(), lanes.len()), (2, 5, 10, 13));
        // Neuron 0's couplings in column 0, rows 0 and 1.
        assert_eq!((lanes.of(0), lanes.of(1)), (0, 5));
        // Neuron 3: two in the table, three after it.
        assert_eq!((4..9).map(|e| lanes.of(e)).collect::<Vec<_>>(), [3, 8, 10, 11, 12]);
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // edges by index, as the CSR numbers them
    fn every_coupling_keeps_its_source_and_receiver() {
        let offsets = [0, 2, 4, 4, 9, 11];
        let sources: Vec<u32> = (0..11).map(|e| 100 + e).collect();
        let lanes = CouplingLanes::new(&offsets, &sources);
        for i in 0..5 {
            for e in offsets[i] as usize..offsets[i + 1] as usize {
                let p = lanes.of(e);
                assert_eq!(lanes.source[p], sources[e]);
                assert_eq!(lanes.target[p] as usize, i);
                assert!(p >= lanes.cells() || lanes.present[p]);
            }
        }
        // Neuron 2 has none: its cells are padding that names itself.
        assert!(!lanes.present[2] && !lanes.present[7]);
        assert_eq!((lanes.source[2], lanes.source[7]), (2, 2));
        assert_eq!(lanes.present.iter().filter(|&&p| p).count(), 8);
    }

    /// A snake's second row: padding at both ends of a unit (its first
    /// neuron's rhythm driver, its last neuron's missing successor) joins the
    /// neighbours' runs.
    #[test]
    fn padding_continues_the_runs_around_it() {
        // Neurons 0, 1: one coupling each; 2..8 a chain (2 ← 3 … 7 ← 6), the
        // last with its predecessor only.
        let mut offsets = vec![0, 1, 2];
        let mut sources = vec![1, 0];
        for i in 2..8u32 {
            sources.push(if i == 2 { 0 } else { i - 1 });
            if i < 7 {
                sources.push(i + 1);
            }
            offsets.push(sources.len() as u32);
        }
        let lanes = CouplingLanes::new(&offsets, &sources);
        assert_eq!(lanes.width, 2);
        // Row 1: padding, padding, 3, 4, 5, 6, 7, padding: one run 1..=8 would
        // leave the columns; two runs.
        let runs: Vec<_> = lanes.row_sources[1].iter().collect();
        assert_eq!(runs, [(0, 1, 7), (7, 7, 1)], "{:?}", lanes.run_sources(1));
        // The real couplings keep their sources.
        for (i, &s) in lanes.run_sources(1).iter().enumerate() {
            if lanes.present[8 + i] {
                assert_eq!(s, lanes.source[8 + i]);
            }
        }
    }

    #[test]
    fn runs_cover_an_index_in_order() {
        // A chain's predecessors (0, 0, 1, …), a long run, then strays.
        let mut index: Vec<u32> = (0..20).map(|i: u32| i.saturating_sub(1)).collect();
        index.extend([5, 3, 3, 40, 41, 42]);
        let runs = IndexRuns::new(&index);
        assert_eq!(runs.len(), 6, "{runs:?}");
        let mut expanded = Vec::new();
        for (at, from, len) in runs.iter() {
            assert_eq!(at, expanded.len());
            expanded.extend((from..from + len).map(|i| i as u32));
        }
        assert_eq!(expanded, index);
    }

    #[test]
    fn padding_adds_nothing_even_to_negative_zero() {
        for sum in [-0.0, 0.0, 1.5, -2.0, f64::INFINITY] {
            assert_eq!((sum + term_or_nothing(false, 7.0)).to_bits(), f64::to_bits(sum));
        }
    }
}
