//! Interpolation tables: aerodynamic coefficients, inflation histories, wind profiles.
//!
//! All tables interpolate linearly (bilinearly for [`Table2`], trilinearly for [`Table3`]) and are CLAMPED outside their
//! grid: below the first grid point the first value is returned, above the last the last value
//! (per axis for [`Table2`]). There is no extrapolation. A NaN lookup coordinate gives NaN, so a
//! bad state shows up downstream instead of being silently mapped to an edge value.
//!
//! Grids must be finite and strictly increasing; values must be finite. The constructors check
//! this and report the field name given by the caller (e.g. `forebody.aero.ca`) with the
//! offending index and value. Lookups never allocate and never panic.

use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::{CoreError, CoreResult};

/// Position of `x` in `grid` (non-empty, strictly increasing): indices `(i, j)` of the bracketing
/// nodes and the fraction `t ∈ [0, 1]` from node i to node j, clamped at both ends. For a
/// single-point grid `i == j == 0`. For NaN `t` is NaN.
///
/// Largest interior-node count searched by counting rather than bisection.
const LINEAR_SEARCH_MAX: usize = 32;

/// [`locate`]'s answer where no search is needed: a grid of one node, or x at or beyond
/// either end (clamped there).
#[inline(always)]
fn at_an_end(grid: &[f64], x: f64) -> Option<(usize, usize, f64)> {
    let n = grid.len();
    if n < 2 {
        // A constant: t = 0 whatever x is, but NaN stays NaN like everywhere else.
        return Some((0, 0, if x.is_nan() { f64::NAN } else { 0.0 }));
    }
    if x <= grid[0] {
        return Some((0, 1, 0.0));
    }
    if x >= grid[n - 1] {
        return Some((n - 2, n - 1, 1.0));
    }
    None
}

/// Counts the interior nodes at or below `x` (grids up to [`LINEAR_SEARCH_MAX`] interior
/// nodes, the usual aero and wind tables) or bisects (`partition_point`) larger ones.
#[inline(always)]
pub(crate) fn locate(grid: &[f64], x: f64) -> (usize, usize, f64) {
    if let Some(end) = at_an_end(grid, x) {
        return end;
    }
    let n = grid.len();
    // Number of interior nodes <= x; the interval is [i, i + 1] with i in 0..=n-2.
    // (A NaN x fails every comparison: i = 0 and t = NaN.) Small grids count branch-free
    // (vectorised compares, no mispredicted branches); large ones bisect.
    let interior = &grid[1..n - 1];
    let i = if interior.len() <= LINEAR_SEARCH_MAX {
        interior.iter().map(|&g| usize::from(g <= x)).sum()
    } else {
        interior.partition_point(|&g| g <= x)
    };
    let (a, b) = (grid[i], grid[i + 1]);
    (i, i + 1, (x - a) / (b - a))
}

/// The interior nodes of a grid (all but its ends) padded with +inf to a whole number of
/// 4-lane blocks: what [`locate_padded`] counts. (+inf is at or below no finite x, and the
/// count only runs for x strictly inside the grid, or NaN.) Grids with more interior nodes
/// than [`LINEAR_SEARCH_MAX`] are bisected and get no padding.
fn padded_interior(grid: &[f64]) -> Box<[f64]> {
    let n = grid.len();
    if n < 3 || n - 2 > LINEAR_SEARCH_MAX {
        return Box::new([]);
    }
    let interior = &grid[1..n - 1];
    let mut padded = Vec::with_capacity(interior.len().div_ceil(4) * 4);
    padded.extend_from_slice(interior);
    padded.resize(padded.capacity(), f64::INFINITY);
    padded.into_boxed_slice()
}

/// How many of `padded`'s values are at or below `x`: the blocks of 4 counted in full, with
/// no loop and no remainder (one fixed-length arm per grid size up to [`LINEAR_SEARCH_MAX`]
/// interior nodes). The same count as [`locate`]'s over the unpadded interior.
#[inline(always)]
fn count_at_or_below(padded: &[f64], x: f64) -> usize {
    #[inline(always)]
    fn blocks<const N: usize>(p: &[f64], x: f64) -> usize {
        let mut lanes = [0u64; 4];
        for block in p[..N].chunks_exact(4) {
            for (lane, &g) in lanes.iter_mut().zip(block) {
                *lane += u64::from(g <= x);
            }
        }
        (lanes[0] + lanes[1] + lanes[2] + lanes[3]) as usize
    }
    match padded.len() {
        0 => 0,
        4 => blocks::<4>(padded, x),
        8 => blocks::<8>(padded, x),
        12 => blocks::<12>(padded, x),
        16 => blocks::<16>(padded, x),
        20 => blocks::<20>(padded, x),
        24 => blocks::<24>(padded, x),
        28 => blocks::<28>(padded, x),
        32 => blocks::<32>(padded, x),
        _ => padded.iter().map(|&g| usize::from(g <= x)).sum(),
    }
}

/// [`locate`] for a grid whose [`padded_interior`] is `padded`: the same indices and the same
/// fraction, bit for bit (`tests::padded_locate_is_locate`), with the count over whole
/// blocks and the bracketing nodes read without bounds checks.
#[inline(always)]
pub(crate) fn locate_padded(grid: &[f64], padded: &[f64], x: f64) -> (usize, usize, f64) {
    if let Some(end) = at_an_end(grid, x) {
        return end;
    }
    let n = grid.len();
    let i = if n - 2 <= LINEAR_SEARCH_MAX {
        count_at_or_below(padded, x)
    } else {
        grid[1..n - 1].partition_point(|&g| g <= x)
    };
    // i <= n - 2 already (at most the n - 2 interior nodes are counted); the min says so to
    // the compiler, which then reads both nodes unchecked.
    let i = i.min(n - 2);
    let (a, b) = (grid[i], grid[i + 1]);
    (i, i + 1, (x - a) / (b - a))
}

/// The interval a table's axis was last located in: tried first by [`locate_hinted`]. A hint,
/// not part of the table's value: any index gives the same result (a wrong one only costs
/// the search), so it is compared equal always and relaxed atomics suffice (a model shared by
/// threads stays `Sync`; on x86-64 a relaxed load or store is a plain move).
#[derive(Debug, Default)]
pub(crate) struct Hint(AtomicUsize);

impl Clone for Hint {
    fn clone(&self) -> Self {
        Hint(AtomicUsize::new(self.0.load(Ordering::Relaxed)))
    }
}

impl PartialEq for Hint {
    fn eq(&self, _: &Hint) -> bool {
        true
    }
}

/// [`locate_padded`], trying the interval `hint` holds first: if `grid[h] <= x < grid[h + 1]`
/// the interval is h (the count of interior nodes at or below x, as the grid increases
/// strictly) and the fraction is computed from the same two nodes, so the result is the
/// search's bit for bit (at x = grid[0], h = 0: (x - grid[0]) / w = +0, the clamp's 0).
/// Otherwise it searches and remembers the interval found.
#[inline(always)]
pub(crate) fn locate_hinted(
    grid: &[f64],
    padded: &[f64],
    hint: &Hint,
    x: f64,
) -> (usize, usize, f64) {
    let h = hint.0.load(Ordering::Relaxed);
    if let (Some(&a), Some(&b)) = (grid.get(h), grid.get(h.wrapping_add(1))) {
        if a <= x && x < b {
            return (h, h + 1, (x - a) / (b - a));
        }
    }
    let found = locate_padded(grid, padded, x);
    hint.0.store(found.0, Ordering::Relaxed);
    found
}

/// Linear interpolation, exact at t = 0 and t = 1.
#[inline]
pub(crate) fn lerp(a: f64, b: f64, t: f64) -> f64 {
    (1.0 - t) * a + t * b
}

/// Checks the grid held by the scenario field `field` (`stages[1].ct_mach`): non-empty, finite,
/// strictly increasing. Called before a table is built on it, so that the error names the
/// grid's own field rather than the table's.
pub fn check_grid_field(field: &str, grid: &[f64]) -> CoreResult<()> {
    let name = field.rsplit('.').next().unwrap_or(field);
    check_grid(field, name, grid)
}

/// Checks that the table held by `field` has one value per point of the grid held by
/// `grid_field` (both scenario fields), naming the table's field.
pub fn check_len_field(
    field: &str,
    values: usize,
    grid_field: &str,
    grid: usize,
) -> CoreResult<()> {
    if values == grid {
        return Ok(());
    }
    let grid_name = grid_field.rsplit('.').next().unwrap_or(grid_field);
    Err(CoreError::table(
        field,
        format!("has {values} values; its length must equal len({grid_name}) = {grid}"),
    ))
}

/// Checks a grid: non-empty, finite, strictly increasing. `name` is the grid's name in messages.
pub(crate) fn check_grid(field: &str, name: &str, grid: &[f64]) -> CoreResult<()> {
    if grid.is_empty() {
        return Err(CoreError::table(field, format!("{name} grid is empty")));
    }
    check_finite(field, name, grid)?;
    for i in 1..grid.len() {
        if grid[i] <= grid[i - 1] {
            return Err(CoreError::table(
                field,
                format!(
                    "{name} grid is not strictly increasing: {name}[{i}] = {} <= {name}[{}] = {}",
                    grid[i],
                    i - 1,
                    grid[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

fn check_finite(field: &str, name: &str, v: &[f64]) -> CoreResult<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(CoreError::table(
            field,
            format!("{name}[{i}] = {} is not finite", v[i]),
        )),
        None => Ok(()),
    }
}

fn check_len(field: &str, grid: &str, n: usize, name: &str, m: usize) -> CoreResult<()> {
    if n == m {
        Ok(())
    } else {
        Err(CoreError::table(
            field,
            format!("{name} has {m} values but the {grid} grid has {n} points (expected {n})"),
        ))
    }
}

/// One-dimensional table y(x), linear between nodes, clamped outside `[x[0], x[n-1]]`.
/// A single-point table is a constant.
#[derive(Clone, Debug, PartialEq)]
pub struct Table1 {
    x: Vec<f64>,
    y: Vec<f64>,
    /// `x`'s interior, padded for the search ([`padded_interior`]).
    x_search: Box<[f64]>,
    x_hint: Hint,
}

impl Table1 {
    /// Checked constructor. `field` names the table in errors (e.g. `forebody.aero.ca`).
    /// Requires: `x` non-empty, finite, strictly increasing; `y` finite, same length as `x`.
    pub fn new(field: &str, x: Vec<f64>, y: Vec<f64>) -> CoreResult<Self> {
        check_grid(field, "x", &x)?;
        check_len(field, "x", x.len(), "y", y.len())?;
        check_finite(field, "y", &y)?;
        let x_search = padded_interior(&x);
        Ok(Table1 {
            x,
            y,
            x_search,
            x_hint: Hint::default(),
        })
    }

    /// A table that is `v` everywhere. `v` is not checked (use [`Table1::new`] for user data).
    pub fn constant(v: f64) -> Self {
        Table1 {
            x: vec![0.0],
            y: vec![v],
            x_search: Box::new([]),
            x_hint: Hint::default(),
        }
    }

    /// Value at `x`: linear interpolation, clamped to the end values outside the grid.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> f64 {
        let (i, j, t) = locate_hinted(&self.x, &self.x_search, &self.x_hint, x);
        lerp(self.y[i], self.y[j], t)
    }

    /// The grid.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The values at the grid points.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// A copy with every value multiplied by `k` (e.g. a dispersion factor on a coefficient).
    pub fn scaled(&self, k: f64) -> Self {
        Table1 {
            x: self.x.clone(),
            y: self.y.iter().map(|v| v * k).collect(),
            x_search: self.x_search.clone(),
            x_hint: self.x_hint.clone(),
        }
    }
}

/// Two-dimensional table v(row, col) on a rectangular grid (e.g. rows = angle of attack,
/// columns = Mach), bilinear inside, clamped per axis outside. A single row or column is
/// allowed (the table is then linear in the other coordinate only).
#[derive(Clone, Debug, PartialEq)]
pub struct Table2 {
    rows: Vec<f64>,
    cols: Vec<f64>,
    /// Row-major: `values[r * cols.len() + c]`.
    values: Vec<f64>,
    /// The grids' interiors, padded for the search ([`padded_interior`]).
    rows_search: Box<[f64]>,
    cols_search: Box<[f64]>,
    /// The intervals last located ([`locate_hinted`]).
    rows_hint: Hint,
    cols_hint: Hint,
}

impl Table2 {
    /// Checked constructor. `values[r][c]` is the value at `(rows[r], cols[c])`; `values` must
    /// have `rows.len()` rows of `cols.len()` finite values each. Both grids must be non-empty,
    /// finite and strictly increasing. `field` names the table in errors.
    pub fn new(
        field: &str,
        rows: Vec<f64>,
        cols: Vec<f64>,
        values: Vec<Vec<f64>>,
    ) -> CoreResult<Self> {
        Self::from_rows(field, rows, cols, &values)
    }

    /// [`Table2::new`] reading `values` where they are (a scenario's table, compiled per
    /// Monte Carlo sample, is not copied row by row first).
    pub fn from_rows(
        field: &str,
        rows: Vec<f64>,
        cols: Vec<f64>,
        values: &[Vec<f64>],
    ) -> CoreResult<Self> {
        check_grid(field, "row", &rows)?;
        check_grid(field, "column", &cols)?;
        if values.len() != rows.len() {
            return Err(CoreError::table(
                field,
                format!(
                    "values has {} rows but the row grid has {} points (expected {} rows of {})",
                    values.len(),
                    rows.len(),
                    rows.len(),
                    cols.len()
                ),
            ));
        }
        let mut flat = Vec::with_capacity(rows.len() * cols.len());
        for (r, row) in values.iter().enumerate() {
            let n = cols.len();
            if row.len() != n {
                return Err(CoreError::table(
                    field,
                    format!(
                        "values[{r}] has {} entries, expected {n} (one per column grid point)",
                        row.len(),
                    ),
                ));
            }
            if let Some(c) = row.iter().position(|v| !v.is_finite()) {
                return Err(CoreError::table(
                    field,
                    format!("values[{r}][{c}] = {} is not finite", row[c]),
                ));
            }
            flat.extend_from_slice(row);
        }
        let (rows_search, cols_search) = (padded_interior(&rows), padded_interior(&cols));
        Ok(Table2 {
            rows,
            cols,
            values: flat,
            rows_search,
            cols_search,
            rows_hint: Hint::default(),
            cols_hint: Hint::default(),
        })
    }

    /// Where `(row, col)` falls in the grid, clamped: reusable by `eval_cell` on every table
    /// with the same grids (one search for several coefficients). Inlined: with the
    /// intervals remembered it is a few compares, less than a call's own cost.
    #[inline(always)]
    pub fn cell(&self, row: f64, col: f64) -> Cell {
        let (r0, r1, tr) = locate_hinted(&self.rows, &self.rows_search, &self.rows_hint, row);
        let (c0, c1, tc) = locate_hinted(&self.cols, &self.cols_search, &self.cols_hint, col);
        let nc = self.cols.len();
        Cell {
            at: r0 * nc + c0,
            next_row: (r1 - r0) * nc,
            next_col: c1 - c0,
            tr,
            tc,
        }
    }

    /// Bilinear value at a cell found by `cell` on a table with the same grids.
    #[inline]
    pub fn eval_cell(&self, cell: &Cell) -> f64 {
        let v = |k: usize| self.values.get(k).copied().unwrap_or(f64::NAN);
        let (k, dr, dc) = (cell.at, cell.next_row, cell.next_col);
        lerp(
            lerp(v(k), v(k + dc), cell.tc),
            lerp(v(k + dr), v(k + dr + dc), cell.tc),
            cell.tr,
        )
    }

    /// Whether `other` has exactly the same grids (so cells are interchangeable).
    pub fn same_grids(&self, other: &Table2) -> bool {
        self.rows == other.rows && self.cols == other.cols
    }

    /// Bilinear value at `(row, col)`, each coordinate clamped to its grid.
    #[inline]
    pub fn eval(&self, row: f64, col: f64) -> f64 {
        let (r0, r1, tr) = locate_padded(&self.rows, &self.rows_search, row);
        let (c0, c1, tc) = locate_padded(&self.cols, &self.cols_search, col);
        let nc = self.cols.len();
        let v = |r: usize, c: usize| self.values[r * nc + c];
        lerp(
            lerp(v(r0, c0), v(r0, c1), tc),
            lerp(v(r1, c0), v(r1, c1), tc),
            tr,
        )
    }

    /// The row grid.
    pub fn rows(&self) -> &[f64] {
        &self.rows
    }

    /// The column grid.
    pub fn cols(&self) -> &[f64] {
        &self.cols
    }

    /// The values, row-major (`[r * cols().len() + c]`).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// A copy with every value multiplied by `k`.
    pub fn scaled(&self, k: f64) -> Self {
        Table2 {
            rows: self.rows.clone(),
            cols: self.cols.clone(),
            values: self.values.iter().map(|v| v * k).collect(),
            rows_search: self.rows_search.clone(),
            cols_search: self.cols_search.clone(),
            rows_hint: self.rows_hint.clone(),
            cols_hint: self.cols_hint.clone(),
        }
    }
}

/// A located grid cell of a `Table2`: the flat index of its lower corner, the steps to the
/// next row and column (0 on a one-point axis) and the interpolation weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    at: usize,
    next_row: usize,
    next_col: usize,
    tr: f64,
    tc: f64,
}

/// Three-dimensional table v(x0, x1, x2) on a rectangular grid (e.g. angle of attack,
/// sideslip, Mach), trilinear inside, clamped per axis outside. An axis of a single point is
/// allowed (the table is then constant along it).
#[derive(Clone, Debug, PartialEq)]
pub struct Table3 {
    grids: [Vec<f64>; 3],
    /// `values[(i * n1 + j) * n2 + k]` is the value at `(grids[0][i], grids[1][j], grids[2][k])`.
    values: Vec<f64>,
}

impl Table3 {
    /// Checked constructor. `values[i][j][k]` is the value at `(grids[0][i], grids[1][j],
    /// grids[2][k])`; each grid must be non-empty, finite and strictly increasing, and
    /// `names` are the grids' names in messages. A wrong shape or a non-finite value is
    /// reported at its entry of `field` (`forebody.aero.cy[2][3]`).
    pub fn new(
        field: &str,
        names: [&str; 3],
        grids: [Vec<f64>; 3],
        values: &[Vec<Vec<f64>>],
    ) -> CoreResult<Self> {
        for (name, grid) in names.iter().zip(&grids) {
            check_grid(field, name, grid)?;
        }
        let [n0, n1, n2] = [grids[0].len(), grids[1].len(), grids[2].len()];
        let count = |at: String, got: usize, want: usize, name: &str| -> CoreResult<()> {
            if got == want {
                return Ok(());
            }
            Err(CoreError::table(
                at,
                format!("has {got} entries, expected {want} (one per {name} grid point)"),
            ))
        };
        count(field.to_string(), values.len(), n0, names[0])?;
        let mut flat = Vec::with_capacity(n0 * n1 * n2);
        for (i, plane) in values.iter().enumerate() {
            count(format!("{field}[{i}]"), plane.len(), n1, names[1])?;
            for (j, row) in plane.iter().enumerate() {
                count(format!("{field}[{i}][{j}]"), row.len(), n2, names[2])?;
                if let Some(k) = row.iter().position(|v| !v.is_finite()) {
                    return Err(CoreError::table(
                        format!("{field}[{i}][{j}][{k}]"),
                        format!("{} is not finite", row[k]),
                    ));
                }
                flat.extend_from_slice(row);
            }
        }
        Ok(Table3 {
            grids,
            values: flat,
        })
    }

    /// Where `x` falls in the grid, clamped per axis: reusable by `eval_cell` on every table
    /// with the same grids (one search for several coefficients).
    #[inline]
    pub fn cell(&self, x: [f64; 3]) -> Cell3 {
        let at: [(usize, usize, f64); 3] = std::array::from_fn(|a| locate(&self.grids[a], x[a]));
        Cell3 {
            lo: at.map(|l| l.0),
            hi: at.map(|l| l.1),
            t: at.map(|l| l.2),
        }
    }

    /// Trilinear value at a cell found by `cell` on a table with the same grids.
    #[inline]
    pub fn eval_cell(&self, c: &Cell3) -> f64 {
        let (n1, n2) = (self.grids[1].len(), self.grids[2].len());
        let v = |i: usize, j: usize, k: usize| {
            self.values
                .get((i * n1 + j) * n2 + k)
                .copied()
                .unwrap_or(f64::NAN)
        };
        let plane = |i: usize| {
            lerp(
                lerp(v(i, c.lo[1], c.lo[2]), v(i, c.lo[1], c.hi[2]), c.t[2]),
                lerp(v(i, c.hi[1], c.lo[2]), v(i, c.hi[1], c.hi[2]), c.t[2]),
                c.t[1],
            )
        };
        lerp(plane(c.lo[0]), plane(c.hi[0]), c.t[0])
    }

    /// Trilinear value at `x`, each coordinate clamped to its grid.
    #[inline]
    pub fn eval(&self, x: [f64; 3]) -> f64 {
        self.eval_cell(&self.cell(x))
    }

    /// Whether `other` has exactly the same grids (so cells are interchangeable).
    pub fn same_grids(&self, other: &Table3) -> bool {
        self.grids == other.grids
    }

    /// The grid of axis `a` (0, 1 or 2).
    pub fn grid(&self, a: usize) -> &[f64] {
        &self.grids[a]
    }

    /// The values, `[(i * n1 + j) * n2 + k]`.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// A copy with every value multiplied by `k`.
    pub fn scaled(&self, k: f64) -> Self {
        Table3 {
            grids: self.grids.clone(),
            values: self.values.iter().map(|v| v * k).collect(),
        }
    }
}

/// A located grid cell of a `Table3` (bracketing indices and weights per axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell3 {
    lo: [usize; 3],
    hi: [usize; 3],
    t: [f64; 3],
}

/// Wind as (north, east) components and an optional down component, m/s, versus altitude
/// (m), linear between altitudes and clamped outside the profile (the lowest/highest wind
/// persists). The components are the velocity of the air (the direction the wind blows
/// TOWARD), in the local north-east-down frame; without a down component the air moves
/// horizontally (a wind table; turbulence adds a vertical gust).
#[derive(Clone, Debug, PartialEq)]
pub struct WindProfile {
    alt_m: Vec<f64>,
    north_mps: Vec<f64>,
    east_mps: Vec<f64>,
    down_mps: Option<Vec<f64>>,
}

impl WindProfile {
    /// Checked constructor: `alt_m` non-empty, finite, strictly increasing; `north_mps` and
    /// `east_mps` finite with one value per altitude. `field` names the profile in errors.
    pub fn new(
        field: &str,
        alt_m: Vec<f64>,
        north_mps: Vec<f64>,
        east_mps: Vec<f64>,
    ) -> CoreResult<Self> {
        check_grid(field, "alt_m", &alt_m)?;
        check_len(field, "alt_m", alt_m.len(), "north_mps", north_mps.len())?;
        check_len(field, "alt_m", alt_m.len(), "east_mps", east_mps.len())?;
        check_finite(field, "north_mps", &north_mps)?;
        check_finite(field, "east_mps", &east_mps)?;
        Ok(WindProfile {
            alt_m,
            north_mps,
            east_mps,
            down_mps: None,
        })
    }

    /// [`WindProfile::new`] with a down component too (`down_mps`, checked the same way).
    pub fn with_down(
        field: &str,
        alt_m: Vec<f64>,
        north_mps: Vec<f64>,
        east_mps: Vec<f64>,
        down_mps: Vec<f64>,
    ) -> CoreResult<Self> {
        check_len(field, "alt_m", alt_m.len(), "down_mps", down_mps.len())?;
        check_finite(field, "down_mps", &down_mps)?;
        let mut w = Self::new(field, alt_m, north_mps, east_mps)?;
        w.down_mps = Some(down_mps);
        Ok(w)
    }

    /// No wind at any altitude.
    pub fn calm() -> Self {
        WindProfile {
            alt_m: vec![0.0],
            north_mps: vec![0.0],
            east_mps: vec![0.0],
            down_mps: None,
        }
    }

    /// (north, east) wind at `alt_m`, m/s: one interval search for both components.
    #[inline(always)]
    pub fn at(&self, alt_m: f64) -> (f64, f64) {
        let (i, j, t) = locate(&self.alt_m, alt_m);
        (
            lerp(self.north_mps[i], self.north_mps[j], t),
            lerp(self.east_mps[i], self.east_mps[j], t),
        )
    }

    /// (north, east, down) wind at `alt_m`, m/s (down 0 without a down component).
    #[inline(always)]
    pub fn at3(&self, alt_m: f64) -> (f64, f64, f64) {
        let (i, j, t) = locate(&self.alt_m, alt_m);
        (
            lerp(self.north_mps[i], self.north_mps[j], t),
            lerp(self.east_mps[i], self.east_mps[j], t),
            match &self.down_mps {
                None => 0.0,
                Some(d) => lerp(d[i], d[j], t),
            },
        )
    }

    /// (north, east, down) wind at grid node `i`, m/s.
    #[inline]
    pub fn node(&self, i: usize) -> (f64, f64, f64) {
        (
            self.north_mps[i],
            self.east_mps[i],
            self.down_mps.as_ref().map_or(0.0, |d| d[i]),
        )
    }

    /// Whether the profile has a down component.
    pub fn has_down(&self) -> bool {
        self.down_mps.is_some()
    }

    /// Down components at the grid altitudes, m/s (None: the air moves horizontally).
    pub fn down_mps(&self) -> Option<&[f64]> {
        self.down_mps.as_deref()
    }

    /// The altitude grid, m.
    pub fn alt_m(&self) -> &[f64] {
        &self.alt_m
    }

    /// North components at the grid altitudes, m/s.
    pub fn north_mps(&self) -> &[f64] {
        &self.north_mps
    }

    /// East components at the grid altitudes, m/s.
    pub fn east_mps(&self) -> &[f64] {
        &self.east_mps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counting_and_bisection_locate_alike() {
        // Non-uniform grids on both sides of LINEAR_SEARCH_MAX, probed at nodes, between
        // nodes, outside and with NaN: the interval and fraction are the bisection's.
        for n in [
            2usize,
            3,
            10,
            LINEAR_SEARCH_MAX + 1,
            LINEAR_SEARCH_MAX + 2,
            90,
        ] {
            let grid: Vec<f64> = (0..n).map(|i| (i as f64).powf(1.3) - 2.0).collect();
            let bisect = |x: f64| {
                let i = grid[1..n - 1].partition_point(|&g| g <= x);
                (i, i + 1, (x - grid[i]) / (grid[i + 1] - grid[i]))
            };
            let mut x = grid[0] - 1.0;
            while x < grid[n - 1] + 1.0 {
                for probe in [x, grid[((x.max(0.0)) as usize).min(n - 1)]] {
                    let got = locate(&grid, probe);
                    if probe > grid[0] && probe < grid[n - 1] {
                        assert_eq!(got, bisect(probe), "n {n} x {probe}");
                    }
                    assert!(got.1 == got.0 + 1 || n < 2);
                }
                x += 0.37;
            }
            let (i, _, t) = locate(&grid, f64::NAN);
            assert_eq!(i, 0);
            assert!(t.is_nan());
        }
    }

    /// Grids of 1 to 40 nodes (both sides of LINEAR_SEARCH_MAX and of every block size),
    /// uneven, some negative.
    fn grids() -> Vec<Vec<f64>> {
        (1..=40usize)
            .map(|n| (0..n).map(|i| (i as f64).powf(1.3) * 0.7 - 3.0).collect())
            .collect()
    }

    /// Probes of a grid: every node, an ulp either side, midpoints, beyond both ends, the
    /// infinities and NaN.
    fn probes(grid: &[f64]) -> Vec<f64> {
        let mut p = vec![f64::NEG_INFINITY, f64::INFINITY, f64::NAN, -1e300, 1e300];
        for w in grid.windows(2) {
            p.push(0.5 * (w[0] + w[1]));
            p.push(w[0] + 0.999 * (w[1] - w[0]));
        }
        for &g in grid {
            p.extend([g, g.next_up(), g.next_down(), g - 1.0, g + 1.0]);
        }
        p
    }

    fn same_location(got: (usize, usize, f64), want: (usize, usize, f64), what: &str) {
        assert!(
            got.0 == want.0
                && got.1 == want.1
                && (got.2.to_bits() == want.2.to_bits() || (got.2.is_nan() && want.2.is_nan())),
            "{what}: {got:?}, want {want:?}"
        );
    }

    #[test]
    fn padded_locate_is_locate() {
        for grid in grids() {
            let padded = padded_interior(&grid);
            assert_eq!(padded.len() % 4, 0);
            for x in probes(&grid) {
                let what = format!("n {} x {x}", grid.len());
                same_location(locate_padded(&grid, &padded, x), locate(&grid, x), &what);
            }
        }
    }

    #[test]
    fn hinted_locate_is_locate_whatever_the_hint() {
        // Every starting hint (valid intervals, the single-point grid's 0, and indices past
        // the end), then a walk through the probes in order, reversed and shuffled, so the
        // hint left by one lookup is tried on the next: the same as a fresh search each time.
        for grid in grids() {
            let padded = padded_interior(&grid);
            let probes = probes(&grid);
            for start in 0..grid.len() + 2 {
                let hint = Hint(AtomicUsize::new(start));
                for &x in &probes {
                    let what = format!("n {} start {start} x {x}", grid.len());
                    same_location(
                        locate_hinted(&grid, &padded, &hint, x),
                        locate(&grid, x),
                        &what,
                    );
                }
            }
            let hint = Hint::default();
            let mut order: Vec<f64> = probes.iter().rev().copied().collect();
            order.extend(probes.iter().step_by(3));
            order.extend(probes.iter().skip(1).step_by(2));
            for x in order {
                let what = format!("n {} walk x {x}", grid.len());
                same_location(
                    locate_hinted(&grid, &padded, &hint, x),
                    locate(&grid, x),
                    &what,
                );
            }
        }
    }

    proptest::proptest! {
        #[test]
        fn hinted_locate_is_locate_for_random_walks(
            n in 1usize..40,
            xs in proptest::collection::vec(-5.0f64..60.0, 1..60),
            start in 0usize..45,
        ) {
            let grid: Vec<f64> = (0..n).map(|i| (i as f64).powf(1.2) - 2.0).collect();
            let padded = padded_interior(&grid);
            let hint = Hint(AtomicUsize::new(start));
            for x in xs {
                let (got, want) = (locate_hinted(&grid, &padded, &hint, x), locate(&grid, x));
                proptest::prop_assert!(
                    got.0 == want.0 && got.1 == want.1 && got.2.to_bits() == want.2.to_bits(),
                    "n {} x {}: {:?} vs {:?}", n, x, got, want
                );
            }
        }
    }

    /// Table1 and Table2 lookups against the formula they had before round 5 (`locate` on
    /// the bare grids, the cell's four corners by row and column), bit for bit, with the
    /// hints left by the lookups before.
    #[test]
    fn lookups_are_the_first_formula_bit_for_bit() {
        let first_bilinear = |t: &Table2, r: f64, c: f64| {
            let (r0, r1, tr) = locate(t.rows(), r);
            let (c0, c1, tc) = locate(t.cols(), c);
            let nc = t.cols().len();
            let v = |i: usize, j: usize| t.values()[i * nc + j];
            lerp(
                lerp(v(r0, c0), v(r0, c1), tc),
                lerp(v(r1, c0), v(r1, c1), tc),
                tr,
            )
        };
        let same = |a: f64, b: f64, what: &str| {
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{what}: {a} vs {b}"
            );
        };
        let gs = grids();
        for (k, rows) in gs.iter().enumerate().step_by(3) {
            let cols = &gs[(k * 7 + 3) % gs.len()];
            let values: Vec<Vec<f64>> = (0..rows.len())
                .map(|i| {
                    (0..cols.len())
                        .map(|j| ((i * 31 + j * 17) % 23) as f64 * 0.37 - 2.0)
                        .collect()
                })
                .collect();
            let t = Table2::new("t", rows.clone(), cols.clone(), values).unwrap();
            let other = t.scaled(-1.5);
            let y: Vec<f64> = rows.iter().map(|r| r.sin()).collect();
            let t1 = Table1::new("t1", rows.clone(), y.clone()).unwrap();
            for r in probes(rows) {
                let first1 = {
                    let (i, j, f) = locate(rows, r);
                    lerp(y[i], y[j], f)
                };
                same(
                    t1.eval(r),
                    first1,
                    &format!("table1 n {} x {r}", rows.len()),
                );
                for c in probes(cols).into_iter().step_by(2) {
                    let what = format!("{}x{} at ({r}, {c})", rows.len(), cols.len());
                    let cell = t.cell(r, c);
                    same(t.eval_cell(&cell), first_bilinear(&t, r, c), &what);
                    same(other.eval_cell(&cell), first_bilinear(&other, r, c), &what);
                    same(t.eval(r, c), first_bilinear(&t, r, c), &what);
                }
            }
        }
    }

    fn err(r: CoreResult<impl std::fmt::Debug>) -> String {
        r.unwrap_err().to_string()
    }

    /// A trilinear function (products of affine factors): exactly what trilinear
    /// interpolation reproduces.
    fn trilinear(x: [f64; 3]) -> f64 {
        (1.0 + 0.5 * x[0]) * (2.0 - 0.25 * x[1]) * (0.5 + x[2]) + 0.3 * x[0] * x[2] - x[1]
    }

    fn table3_of(f: fn([f64; 3]) -> f64) -> Table3 {
        let g = [
            vec![-2.0, 0.0, 1.5, 4.0],
            vec![-1.0, 3.0],
            vec![0.0, 0.4, 0.9],
        ];
        let values: Vec<Vec<Vec<f64>>> = g[0]
            .iter()
            .map(|&a| {
                g[1].iter()
                    .map(|&b| g[2].iter().map(|&c| f([a, b, c])).collect())
                    .collect()
            })
            .collect();
        Table3::new("t3", ["a", "b", "c"], g, &values).unwrap()
    }

    #[test]
    fn table3_exact_on_a_trilinear_function_and_clamped() {
        let t = table3_of(trilinear);
        for x0 in [-2.0, -1.3, 0.0, 0.7, 1.5, 3.99, 4.0] {
            for x1 in [-1.0, 0.2, 2.9, 3.0] {
                for x2 in [0.0, 0.13, 0.4, 0.77, 0.9] {
                    let x = [x0, x1, x2];
                    let (got, want) = (t.eval(x), trilinear(x));
                    assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0), "{x:?}");
                }
            }
        }
        // Outside: each axis clamps to its edge.
        assert_eq!(t.eval([-9.0, 0.5, 0.2]), t.eval([-2.0, 0.5, 0.2]));
        assert_eq!(t.eval([9.0, 7.0, 0.2]), t.eval([4.0, 3.0, 0.2]));
        assert_eq!(t.eval([1.0, -5.0, 2.0]), t.eval([1.0, -1.0, 0.9]));
        assert!(t.eval([f64::NAN, 0.0, 0.0]).is_nan());
        // One cell serves every table on the same grids.
        let u = table3_of(|x| x[0] - x[1] * x[2]);
        assert!(t.same_grids(&u));
        let c = t.cell([0.3, 1.0, 0.5]);
        assert_eq!(u.eval_cell(&c), u.eval([0.3, 1.0, 0.5]));
        assert_eq!(
            t.scaled(2.0).eval([0.3, 1.0, 0.5]),
            2.0 * t.eval([0.3, 1.0, 0.5])
        );
    }

    #[test]
    fn table3_not_trilinear_differs_between_nodes() {
        // A quadratic is matched at the nodes only: the test above can fail.
        let t = table3_of(|x| x[0] * x[0]);
        assert_eq!(t.eval([1.5, 0.0, 0.0]), 2.25);
        assert!((t.eval([0.75, 0.0, 0.0]) - 0.5625).abs() > 0.1);
    }

    #[test]
    fn table3_shape_and_grid_errors_name_the_entry() {
        let g = || [vec![0.0, 1.0], vec![0.0, 1.0, 2.0], vec![0.0, 1.0]];
        let good = vec![vec![vec![1.0; 2]; 3]; 2];
        assert!(Table3::new("f.cy", ["a", "b", "m"], g(), &good).is_ok());
        let mut v = good.clone();
        v.pop();
        let e = err(Table3::new("f.cy", ["a", "b", "m"], g(), &v));
        assert!(
            e.contains("f.cy") && e.contains("one per a grid point"),
            "{e}"
        );
        let mut v = good.clone();
        v[1].pop();
        let e = err(Table3::new("f.cy", ["a", "b", "m"], g(), &v));
        assert!(
            e.contains("f.cy[1]") && e.contains("has 2 entries, expected 3"),
            "{e}"
        );
        let mut v = good.clone();
        v[1][2].push(0.0);
        let e = err(Table3::new("f.cy", ["a", "b", "m"], g(), &v));
        assert!(
            e.contains("f.cy[1][2]") && e.contains("one per m grid point"),
            "{e}"
        );
        let mut v = good.clone();
        v[0][1][1] = f64::NAN;
        let e = err(Table3::new("f.cy", ["a", "b", "m"], g(), &v));
        assert!(
            e.contains("f.cy[0][1][1]") && e.contains("not finite"),
            "{e}"
        );
        let mut grids = g();
        grids[1][2] = 0.5;
        let e = err(Table3::new("f.cy", ["a", "b", "m"], grids, &good));
        assert!(e.contains("b grid is not strictly increasing"), "{e}");
    }

    #[test]
    fn table1_nodes_midpoints_and_clamping() {
        let t = Table1::new("t", vec![-1.0, 0.0, 2.0, 3.0], vec![4.0, 2.0, 6.0, -1.0]).unwrap();
        for (x, y) in t.x().iter().zip(t.y()) {
            assert_eq!(t.eval(*x), *y);
        }
        assert_eq!(t.eval(-0.5), 3.0);
        assert_eq!(t.eval(1.0), 4.0);
        assert_eq!(t.eval(2.5), 2.5);
        assert_eq!(t.eval(0.5), 3.0);
        assert_eq!(t.eval(-10.0), 4.0);
        assert_eq!(t.eval(f64::NEG_INFINITY), 4.0);
        assert_eq!(t.eval(10.0), -1.0);
        assert_eq!(t.eval(f64::INFINITY), -1.0);
        assert!(t.eval(f64::NAN).is_nan());
    }

    #[test]
    fn table1_two_points_and_constant() {
        let t = Table1::new("t", vec![0.0, 1.0], vec![1.0, 3.0]).unwrap();
        assert_eq!(t.eval(0.25), 1.5);
        assert_eq!(t.eval(0.0), 1.0);
        assert_eq!(t.eval(1.0), 3.0);
        let c = Table1::new("c", vec![5.0], vec![0.7]).unwrap();
        for x in [-1e9, 5.0, 1e9] {
            assert_eq!(c.eval(x), 0.7);
        }
        assert_eq!(Table1::constant(1.3).eval(123.0), 1.3);
    }

    #[test]
    fn table1_scaled() {
        let t = Table1::new("t", vec![0.0, 1.0], vec![1.0, 3.0])
            .unwrap()
            .scaled(2.0);
        assert_eq!(t.y(), &[2.0, 6.0]);
        assert_eq!(t.eval(0.5), 4.0);
    }

    #[test]
    fn table1_validation() {
        let f = "forebody.aero.ca";
        let e = err(Table1::new(f, vec![], vec![]));
        assert!(e.contains(f) && e.contains("empty"), "{e}");
        let e = err(Table1::new(f, vec![0.0, 1.0], vec![1.0]));
        assert!(
            e.contains(f) && e.contains("y has 1") && e.contains("expected 2"),
            "{e}"
        );
        let e = err(Table1::new(f, vec![0.0, 1.0, 1.0], vec![1.0, 2.0, 3.0]));
        assert!(e.contains(f) && e.contains("x[2] = 1 <= x[1] = 1"), "{e}");
        let e = err(Table1::new(f, vec![0.0, 2.0, 1.0], vec![1.0, 2.0, 3.0]));
        assert!(e.contains("x[2] = 1 <= x[1] = 2"), "{e}");
        let e = err(Table1::new(f, vec![0.0, f64::NAN], vec![1.0, 2.0]));
        assert!(e.contains(f) && e.contains("x[1] = NaN"), "{e}");
        let e = err(Table1::new(f, vec![0.0, 1.0], vec![1.0, f64::INFINITY]));
        assert!(e.contains(f) && e.contains("y[1] = inf"), "{e}");
    }

    #[test]
    fn table2_bilinear_plane_is_exact() {
        let plane = |r: f64, c: f64| 0.5 + 2.0 * r - 3.0 * c;
        let rows = vec![-10.0, -2.0, 0.0, 5.0, 20.0];
        let cols = vec![0.3, 0.8, 1.2, 2.0];
        let values = rows
            .iter()
            .map(|&r| cols.iter().map(|&c| plane(r, c)).collect())
            .collect();
        let t = Table2::new("t", rows, cols, values).unwrap();
        for r in [-10.0, -7.3, -2.0, -0.1, 0.0, 1.7, 5.0, 19.9, 20.0] {
            for c in [0.3, 0.55, 0.8, 1.0, 1.2, 1.99, 2.0] {
                let e = plane(r, c);
                assert!(
                    (t.eval(r, c) - e).abs() <= 1e-13 * (1.0 + e.abs()),
                    "({r},{c})"
                );
            }
        }
        // Clamped per axis.
        assert_eq!(t.eval(-100.0, 0.3), t.eval(-10.0, 0.3));
        assert_eq!(t.eval(5.0, 9.0), t.eval(5.0, 2.0));
        assert_eq!(t.eval(1e9, -1e9), t.eval(20.0, 0.3));
        assert!(t.eval(f64::NAN, 1.0).is_nan());
        assert!(t.eval(1.0, f64::NAN).is_nan());
    }

    #[test]
    fn table2_nodes_midpoints_scaled_and_degenerate() {
        let t = Table2::new(
            "t",
            vec![0.0, 1.0],
            vec![0.0, 2.0, 4.0],
            vec![vec![1.0, 2.0, 4.0], vec![3.0, 6.0, 0.0]],
        )
        .unwrap();
        assert_eq!(t.eval(1.0, 2.0), 6.0);
        assert_eq!(t.eval(0.0, 4.0), 4.0);
        assert_eq!(t.eval(0.5, 1.0), 3.0); // mean of 1, 2, 3, 6
        assert_eq!(t.eval(0.5, 3.0), 3.0); // mean of 2, 4, 6, 0
        assert_eq!(t.scaled(-2.0).eval(1.0, 2.0), -12.0);
        // One row: linear in the column only; one column: linear in the row only.
        let r = Table2::new("r", vec![3.0], vec![0.0, 1.0], vec![vec![1.0, 2.0]]).unwrap();
        assert_eq!(r.eval(-5.0, 0.5), 1.5);
        let c = Table2::new("c", vec![0.0, 1.0], vec![3.0], vec![vec![1.0], vec![2.0]]).unwrap();
        assert_eq!(c.eval(0.5, 100.0), 1.5);
        let p = Table2::new("p", vec![0.0], vec![0.0], vec![vec![7.0]]).unwrap();
        assert_eq!(p.eval(1.0, -1.0), 7.0);
    }

    #[test]
    fn table2_validation() {
        let f = "forebody.aero.cn";
        let ok_rows = || vec![0.0, 1.0];
        let ok_cols = || vec![0.5, 1.5, 2.5];
        let e = err(Table2::new(f, vec![], ok_cols(), vec![]));
        assert!(e.contains(f) && e.contains("row grid is empty"), "{e}");
        let e = err(Table2::new(f, ok_rows(), vec![], vec![vec![], vec![]]));
        assert!(e.contains(f) && e.contains("column grid is empty"), "{e}");
        let e = err(Table2::new(
            f,
            vec![1.0, 0.0],
            ok_cols(),
            vec![vec![0.0; 3]; 2],
        ));
        assert!(e.contains("row[1] = 0 <= row[0] = 1"), "{e}");
        let e = err(Table2::new(
            f,
            ok_rows(),
            vec![0.5, 0.5, 1.0],
            vec![vec![0.0; 3]; 2],
        ));
        assert!(e.contains("column[1] = 0.5 <= column[0] = 0.5"), "{e}");
        let e = err(Table2::new(f, ok_rows(), ok_cols(), vec![vec![0.0; 3]; 3]));
        assert!(
            e.contains(f) && e.contains("3 rows") && e.contains("expected 2 rows"),
            "{e}"
        );
        let e = err(Table2::new(
            f,
            ok_rows(),
            ok_cols(),
            vec![vec![0.0; 3], vec![0.0; 2]],
        ));
        assert!(e.contains("values[1] has 2 entries, expected 3"), "{e}");
        let e = err(Table2::new(
            f,
            ok_rows(),
            ok_cols(),
            vec![vec![0.0; 3], vec![0.0, f64::NAN, 0.0]],
        ));
        assert!(e.contains(f) && e.contains("values[1][1] = NaN"), "{e}");
        let e = err(Table2::new(
            f,
            vec![0.0, f64::INFINITY],
            ok_cols(),
            vec![vec![0.0; 3]; 2],
        ));
        assert!(e.contains("row[1] = inf"), "{e}");
    }

    #[test]
    fn wind_profile() {
        let w = WindProfile::new(
            "env.wind",
            vec![0.0, 1000.0, 3000.0],
            vec![2.0, 4.0, 0.0],
            vec![0.0, -2.0, -6.0],
        )
        .unwrap();
        assert_eq!(w.at(500.0), (3.0, -1.0));
        assert_eq!(w.at(1000.0), (4.0, -2.0));
        assert_eq!(w.at(2000.0), (2.0, -4.0));
        assert_eq!(w.at(-50.0), (2.0, 0.0));
        assert_eq!(w.at(1e5), (0.0, -6.0));
        assert_eq!(WindProfile::calm().at(1234.0), (0.0, 0.0));
        let f = "env.wind";
        let e = err(WindProfile::new(f, vec![], vec![], vec![]));
        assert!(e.contains(f) && e.contains("empty"), "{e}");
        let e = err(WindProfile::new(
            f,
            vec![0.0, 1.0],
            vec![0.0, 1.0],
            vec![0.0],
        ));
        assert!(
            e.contains(f) && e.contains("east_mps has 1") && e.contains("expected 2"),
            "{e}"
        );
        let e = err(WindProfile::new(
            f,
            vec![0.0, 1.0],
            vec![0.0, f64::NAN],
            vec![0.0, 0.0],
        ));
        assert!(e.contains("north_mps[1] = NaN"), "{e}");
        let e = err(WindProfile::new(
            f,
            vec![0.0, -1.0],
            vec![0.0; 2],
            vec![0.0; 2],
        ));
        assert!(e.contains("alt_m[1] = -1 <= alt_m[0] = 0"), "{e}");
    }
}
