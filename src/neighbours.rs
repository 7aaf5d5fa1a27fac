//! Neighbour search: box sorting with a cell list (thesis §3.6, "box sorting"), and the all-pairs
//! reference it is tested against (claim C7).
//!
//! Two particles are neighbours when `|x_ij| < R`, with `R = κ h` the kernel support radius and
//! `x_ij` the displacement of [`Domain::x_ij`] (the minimum image in a periodic direction). A
//! particle is never its own neighbour: operators add self terms explicitly where the formula has
//! them.
//!
//! The cell list sorts particles into square cells of side `≥ R` (exactly `R` unless a periodic
//! length must be divided into whole cells) with a counting sort, O(N); each particle then scans
//! the 3 × 3 block of cells around its own, O(N) for bounded density. Queries run in parallel over
//! fixed chunks of particles and are concatenated in particle order, so the result is the same
//! whatever the thread count.

use nalgebra::Vector2;
use rayon::prelude::*;

/// Periodicity in x: positions are identified modulo `length`, starting at `x_min` \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicX {
    /// Left end of the periodic interval \[m\].
    pub x_min: f64,
    /// Length of the periodic interval \[m\]; must be at least twice the search radius.
    pub length: f64,
}

/// The topology of the computational domain: open in y, open or periodic in x.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Domain {
    /// `Some` for a domain periodic in x.
    pub periodic_x: Option<PeriodicX>,
}

impl Domain {
    /// An open (non-periodic) domain.
    pub fn open() -> Self {
        Domain { periodic_x: None }
    }

    /// A domain periodic in x over `[x_min, x_min + length)`.
    pub fn periodic_x(x_min: f64, length: f64) -> Self {
        Domain {
            periodic_x: Some(PeriodicX { x_min, length }),
        }
    }

    /// Displacement `x_ij = x_i − x_j`; in a periodic direction, its minimum image
    /// (`|x_ij,x| ≤ L/2`). Every operator and both searches use this one function.
    #[inline(always)]
    pub fn x_ij(&self, x_i: Vector2<f64>, x_j: Vector2<f64>) -> Vector2<f64> {
        let mut d = x_i - x_j;
        if let Some(p) = self.periodic_x {
            let half = 0.5 * p.length;
            if d.x > half {
                d.x -= p.length;
            } else if d.x < -half {
                d.x += p.length;
            }
        }
        d
    }

    /// Maps a position into the periodic interval (no-op in an open domain).
    #[inline]
    pub fn wrap(&self, x: &mut Vector2<f64>) {
        if let Some(p) = self.periodic_x {
            let t = (x.x - p.x_min).rem_euclid(p.length);
            x.x = p.x_min + t;
        }
    }
}

/// Neighbour lists in compressed-row form: the neighbours of particle `i` are
/// `j[offsets[i]..offsets[i+1]]`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct NeighbourList {
    offsets: Vec<usize>,
    j: Vec<u32>,
}

impl NeighbourList {
    /// Empty lists, to be filled by a search (reuses its allocation across steps).
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of particles the lists are for.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True when the lists are for no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours `j` of particle `i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.j[self.offsets[i]..self.offsets[i + 1]]
    }

    /// The neighbour `j` of entry `e` (entries are the lists of all particles, concatenated).
    #[inline(always)]
    pub fn entry(&self, e: usize) -> usize {
        self.j[e] as usize
    }

    /// The particle whose list holds entry `e` (`e < pair_count()`).
    pub fn row_of_entry(&self, e: usize) -> usize {
        self.offsets.partition_point(|&o| o <= e) - 1
    }

    /// Where the neighbours of `i` start among all entries (`offset(len())` is the total).
    #[inline(always)]
    pub fn offset(&self, i: usize) -> usize {
        self.offsets[i]
    }

    /// Total number of (ordered) pairs `i → j`.
    pub fn pair_count(&self) -> usize {
        self.j.len()
    }

    /// Each list sorted by `j`, for comparisons in tests.
    pub fn sorted(&self) -> NeighbourList {
        let mut out = self.clone();
        for i in 0..out.len() {
            let (a, b) = (out.offsets[i], out.offsets[i + 1]);
            out.j[a..b].sort_unstable();
        }
        out
    }
}

/// Why a neighbour search could not be carried out.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum NeighbourError {
    /// A position is NaN or infinite.
    #[error("particle {index} has a non-finite position ({x}, {y})")]
    NonFinitePosition {
        /// Particle index.
        index: usize,
        /// x \[m\].
        x: f64,
        /// y \[m\].
        y: f64,
    },
    /// The search radius is not a positive finite number.
    #[error("search radius must be positive and finite, got {0}")]
    BadRadius(f64),
    /// A periodic length shorter than two search radii would make a particle its own neighbour's
    /// neighbour through two images.
    #[error("periodic length {length} m is shorter than twice the search radius {radius} m")]
    PeriodTooShort {
        /// Periodic length \[m\].
        length: f64,
        /// Search radius \[m\].
        radius: f64,
    },
    /// The particles' bounding box needs more cells than the limit (a particle far outside the
    /// flow, typically after an instability).
    #[error("bounding box needs {cells} cells (limit {limit}); a particle is probably far outside the flow")]
    TooManyCells {
        /// Cells needed.
        cells: usize,
        /// Limit.
        limit: usize,
    },
}

/// Particles per parallel query chunk. Fixed, so that chunking (and hence output) does not depend
/// on the thread count.
const CHUNK: usize = 256;

/// A reusable cell list ("box sorting"). Build it for a set of positions, then query.
#[derive(Debug, Default)]
pub struct CellList {
    radius: f64,
    cell: [f64; 2],
    origin: Vector2<f64>,
    nx: usize,
    ny: usize,
    periodic: bool,
    /// `cell_start[c]..cell_start[c+1]` indexes `sorted` for cell `c = cy * nx + cx`.
    cell_start: Vec<u32>,
    /// Particle indices sorted by cell, ascending index within a cell.
    sorted: Vec<u32>,
    /// Their positions, in the same order: a query scans contiguous memory instead of gathering
    /// each candidate's position by index (same values, so the same lists).
    xs: Vec<Vector2<f64>>,
    /// Cell of each particle.
    cell_of: Vec<u32>,
    /// Per-chunk query buffers: (neighbour counts, neighbour indices).
    chunks: Vec<(Vec<u32>, Vec<u32>)>,
    /// The counting sort's fill pointers, reused.
    fill: Vec<u32>,
}

impl CellList {
    /// An empty cell list; allocations grow on first use and are reused afterwards.
    pub fn new() -> Self {
        Self::default()
    }

    /// The particle indices of the last [`build`](Self::build) sorted by cell (cells in the
    /// order `c = c_y n_x + c_x`), ascending index within a cell.
    pub fn order(&self) -> &[u32] {
        &self.sorted
    }

    fn cell_xy(&self, x: Vector2<f64>) -> (usize, usize) {
        let fx = ((x.x - self.origin.x) / self.cell[0]).floor();
        let fy = ((x.y - self.origin.y) / self.cell[1]).floor();
        let cx = if self.periodic {
            (fx as i64).rem_euclid(self.nx as i64) as usize
        } else {
            (fx.max(0.0) as usize).min(self.nx - 1)
        };
        let cy = (fy.max(0.0) as usize).min(self.ny - 1);
        (cx, cy)
    }

    /// Sorts `x` into cells of side `≥ radius` \[m\]. O(N).
    pub fn build(
        &mut self,
        x: &[Vector2<f64>],
        radius: f64,
        domain: &Domain,
    ) -> Result<(), NeighbourError> {
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(NeighbourError::BadRadius(radius));
        }
        let mut lo = Vector2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = Vector2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for (index, p) in x.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(NeighbourError::NonFinitePosition {
                    index,
                    x: p.x,
                    y: p.y,
                });
            }
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        if x.is_empty() {
            lo = Vector2::zeros();
            hi = Vector2::zeros();
        }
        self.radius = radius;
        self.periodic = domain.periodic_x.is_some();
        if let Some(p) = domain.periodic_x {
            if p.length < 2.0 * radius {
                return Err(NeighbourError::PeriodTooShort {
                    length: p.length,
                    radius,
                });
            }
            self.nx = (p.length / radius).floor() as usize;
            self.cell[0] = p.length / self.nx as f64;
            self.origin.x = p.x_min;
        } else {
            self.cell[0] = radius;
            self.nx = ((hi.x - lo.x) / radius).floor() as usize + 1;
            self.origin.x = lo.x;
        }
        self.cell[1] = radius;
        self.ny = ((hi.y - lo.y) / radius).floor() as usize + 1;
        self.origin.y = lo.y;

        let cells = self.nx.saturating_mul(self.ny);
        let limit = 4 * x.len() + (1 << 20);
        if cells > limit {
            return Err(NeighbourError::TooManyCells { cells, limit });
        }

        // Counting sort by cell, stable in the particle index.
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        self.cell_of.clear();
        self.cell_of.reserve(x.len());
        for p in x {
            let (cx, cy) = self.cell_xy(*p);
            let c = cy * self.nx + cx;
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.sorted.clear();
        self.sorted.resize(x.len(), 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.cell_start[..cells]);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.fill[c as usize];
            self.sorted[*slot as usize] = i as u32;
            *slot += 1;
        }
        self.xs.clear();
        self.xs.extend(self.sorted.iter().map(|&i| x[i as usize]));
        Ok(())
    }

    /// Sorts the particles with `keep(i)` into the cells of `grid` (as its last
    /// [`build`](Self::build) placed them): the same cells, in the same order,
    /// each holding the kept particles in ascending index. A point query then returns exactly
    /// the kept subsequence of what the same query on `grid` returns, so a sum over it is the
    /// same to the last bit, for a fraction of the scan. For point queries only.
    pub fn build_subset_of(&mut self, grid: &CellList, keep: impl Fn(usize) -> bool) {
        self.radius = grid.radius;
        self.cell = grid.cell;
        self.origin = grid.origin;
        self.nx = grid.nx;
        self.ny = grid.ny;
        self.periodic = grid.periodic;
        let cells = self.nx * self.ny;
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        self.cell_of.clear();
        for (i, &c) in grid.cell_of.iter().enumerate() {
            if keep(i) {
                self.cell_start[c as usize + 1] += 1;
            }
        }
        for c in 0..cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        // `grid.sorted` runs through the cells in order, ascending index within each: its kept
        // entries are this list's `sorted`, cell by cell.
        self.sorted.clear();
        self.xs.clear();
        for (&i, &x_i) in grid.sorted.iter().zip(&grid.xs) {
            if keep(i as usize) {
                self.sorted.push(i);
                self.xs.push(x_i);
            }
        }
    }

    /// Columns of the 3-wide stencil around `cx`, without repeats (a periodic direction with
    /// only two cells would otherwise visit one column twice).
    fn columns(&self, cx: usize) -> ([usize; 3], usize) {
        let mut cols = [0usize; 3];
        let mut n = 0;
        for d in [-1i64, 0, 1] {
            let c = cx as i64 + d;
            let c = if self.periodic {
                c.rem_euclid(self.nx as i64)
            } else if c < 0 || c >= self.nx as i64 {
                continue;
            } else {
                c
            } as usize;
            if !cols[..n].contains(&c) {
                cols[n] = c;
                n += 1;
            }
        }
        (cols, n)
    }

    /// Appends the neighbours of `x_i` (excluding particle `skip`) among the positions of the last
    /// build to `out`.
    #[inline]
    fn neighbours_of(&self, domain: &Domain, x_i: Vector2<f64>, skip: usize, out: &mut Vec<u32>) {
        let r2 = self.radius * self.radius;
        let (cx, cy) = self.cell_xy(x_i);
        let (cols, ncols) = self.columns(cx);
        let y0 = cy.saturating_sub(1);
        let y1 = (cy + 1).min(self.ny - 1);
        for yy in y0..=y1 {
            for &xx in &cols[..ncols] {
                let c = yy * self.nx + xx;
                let (a, b) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
                // Branch-free append: every candidate is written, and the length advances only
                // past those inside the support (whether a candidate is kept is close to random
                // in the scan order, so a branch on it is mispredicted often).
                let mut len = out.len();
                out.resize(len + (b - a), 0);
                for (&j, &x_j) in self.sorted[a..b].iter().zip(&self.xs[a..b]) {
                    let d = domain.x_ij(x_i, x_j);
                    out[len] = j;
                    len += usize::from((d.norm_squared() < r2) & (j as usize != skip));
                }
                out.truncate(len);
            }
        }
    }

    /// Fills `out` with the neighbour lists of all particles of the last [`build`](Self::build)
    /// (`x` must be the same positions). Parallel over fixed chunks; deterministic.
    pub fn query(&mut self, x: &[Vector2<f64>], domain: &Domain, out: &mut NeighbourList) {
        let n = x.len();
        assert_eq!(
            n,
            self.cell_of.len(),
            "query with positions other than those built"
        );
        let nchunks = n.div_ceil(CHUNK);
        if self.chunks.len() < nchunks {
            self.chunks.resize_with(nchunks, Default::default);
        }
        let mut chunks = std::mem::take(&mut self.chunks);
        let this = &*self;
        chunks[..nchunks]
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, (counts, js))| {
                counts.clear();
                js.clear();
                let end = ((c + 1) * CHUNK).min(n);
                for (i, &x_i) in x.iter().enumerate().take(end).skip(c * CHUNK) {
                    let before = js.len();
                    this.neighbours_of(domain, x_i, i, js);
                    counts.push((js.len() - before) as u32);
                }
            });
        out.offsets.clear();
        out.offsets.reserve(n + 1);
        out.offsets.push(0);
        out.j.clear();
        for (counts, js) in &chunks[..nchunks] {
            for &k in counts {
                let last = *out.offsets.last().unwrap();
                out.offsets.push(last + k as usize);
            }
            out.j.extend_from_slice(js);
        }
        self.chunks = chunks;
    }

    /// Build and query in one call.
    pub fn search(
        &mut self,
        x: &[Vector2<f64>],
        radius: f64,
        domain: &Domain,
        out: &mut NeighbourList,
    ) -> Result<(), NeighbourError> {
        self.build(x, radius, domain)?;
        self.query(x, domain, out);
        Ok(())
    }

    /// Neighbours (within the built radius, among the positions of the last build) of an
    /// arbitrary point, e.g. an observer probe.
    pub fn neighbours_of_point(&self, domain: &Domain, point: Vector2<f64>) -> Vec<u32> {
        let mut out = Vec::new();
        self.neighbours_of_point_into(domain, point, &mut out);
        out
    }

    /// As [`neighbours_of_point`](Self::neighbours_of_point), into a caller-owned buffer
    /// (cleared first), for use in loops.
    pub fn neighbours_of_point_into(
        &self,
        domain: &Domain,
        point: Vector2<f64>,
        out: &mut Vec<u32>,
    ) {
        out.clear();
        self.neighbours_of(domain, point, usize::MAX, out);
    }
}

/// The obviously correct O(N²) reference: every pair tested with the same [`Domain::x_ij`] and
/// the same strict `|x_ij|² < R²`. Lists come out sorted by `j`. For tests only; far too slow for
/// runs.
pub fn all_pairs(x: &[Vector2<f64>], radius: f64, domain: &Domain) -> NeighbourList {
    let r2 = radius * radius;
    let mut out = NeighbourList::new();
    out.offsets.push(0);
    for (i, &x_i) in x.iter().enumerate() {
        for (j, &x_j) in x.iter().enumerate() {
            if i != j && domain.x_ij(x_i, x_j).norm_squared() < r2 {
                out.j.push(j as u32);
            }
        }
        out.offsets.push(out.j.len());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_cell_periodic_strip_has_no_duplicates() {
        // L = 2R gives two cells in x; the stencil must not visit a column twice.
        let domain = Domain::periodic_x(0.0, 2.0);
        let x: Vec<_> = (0..8).map(|k| Vector2::new(0.25 * k as f64, 0.1)).collect();
        let mut cl = CellList::new();
        let mut nl = NeighbourList::new();
        cl.search(&x, 1.0, &domain, &mut nl).unwrap();
        assert_eq!(nl.sorted(), all_pairs(&x, 1.0, &domain));
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let mut cl = CellList::new();
        let mut nl = NeighbourList::new();
        let x = vec![Vector2::new(0.0, f64::NAN)];
        assert!(matches!(
            cl.search(&x, 1.0, &Domain::open(), &mut nl),
            Err(NeighbourError::NonFinitePosition { index: 0, .. })
        ));
        assert_eq!(
            cl.search(&[], -1.0, &Domain::open(), &mut nl),
            Err(NeighbourError::BadRadius(-1.0))
        );
        let far = vec![Vector2::new(0.0, 0.0), Vector2::new(1e9, 1e9)];
        assert!(matches!(
            cl.search(&far, 1.0, &Domain::open(), &mut nl),
            Err(NeighbourError::TooManyCells { .. })
        ));
        assert!(matches!(
            cl.search(&[], 1.0, &Domain::periodic_x(0.0, 1.5), &mut nl),
            Err(NeighbourError::PeriodTooShort { .. })
        ));
    }

    #[test]
    fn empty_set() {
        let mut cl = CellList::new();
        let mut nl = NeighbourList::new();
        cl.search(&[], 1.0, &Domain::open(), &mut nl).unwrap();
        assert!(nl.is_empty());
    }

    #[test]
    fn a_subset_cell_list_returns_the_kept_subsequence_of_the_full_query() {
        // The wall-velocity fits query the moving particles only through `build_subset_of`; their
        // sums are the same as over the full query only if the subset query returns exactly the
        // kept candidates in the same order. Checked at particles and at points off the lattice.
        let (dx, dy) = (2e-3, 7.7e-4);
        let mut x = crate::lattice::rectangular(0..=40, 0..=30, dx, dy, Vector2::zeros());
        crate::lattice::jitter(&mut x, dx, dy, 0.3, 11);
        let keep = |j: usize| (j * 7919) % 5 < 2;
        let domain = Domain::open();
        let mut full = CellList::new();
        full.build(&x, 9.6e-3, &domain).unwrap();
        let mut subset = CellList::new();
        subset.build_subset_of(&full, keep);
        let mut checked = 0;
        for q in x
            .iter()
            .step_by(7)
            .map(|p| p + Vector2::new(0.3 * dx, -0.2 * dy))
        {
            let expected: Vec<u32> = full
                .neighbours_of_point(&domain, q)
                .into_iter()
                .filter(|&j| keep(j as usize))
                .collect();
            let got = subset.neighbours_of_point(&domain, q);
            assert_eq!(got, expected, "at {q:?}");
            checked += got.len();
        }
        assert!(
            checked > 1000,
            "the queries found kept neighbours ({checked})"
        );
    }
}
