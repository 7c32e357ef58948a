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

use crate::error::{CoreError, CoreResult};

/// Position of `x` in `grid` (non-empty, strictly increasing): indices `(i, j)` of the bracketing
/// nodes and the fraction `t ∈ [0, 1]` from node i to node j, clamped at both ends. For a
/// single-point grid `i == j == 0`. For NaN `t` is NaN.
///
/// Largest interior-node count searched by counting rather than bisection.
const LINEAR_SEARCH_MAX: usize = 32;

/// Counts the interior nodes at or below `x` (grids up to [`LINEAR_SEARCH_MAX`] interior
/// nodes, the usual aero and wind tables) or bisects (`partition_point`) larger ones.
#[inline(always)]
pub(crate) fn locate(grid: &[f64], x: f64) -> (usize, usize, f64) {
    let n = grid.len();
    if n < 2 {
        // A constant: t = 0 whatever x is, but NaN stays NaN like everywhere else.
        return (0, 0, if x.is_nan() { f64::NAN } else { 0.0 });
    }
    if x <= grid[0] {
        return (0, 1, 0.0);
    }
    if x >= grid[n - 1] {
        return (n - 2, n - 1, 1.0);
    }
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
}

impl Table1 {
    /// Checked constructor. `field` names the table in errors (e.g. `forebody.aero.ca`).
    /// Requires: `x` non-empty, finite, strictly increasing; `y` finite, same length as `x`.
    pub fn new(field: &str, x: Vec<f64>, y: Vec<f64>) -> CoreResult<Self> {
        check_grid(field, "x", &x)?;
        check_len(field, "x", x.len(), "y", y.len())?;
        check_finite(field, "y", &y)?;
        Ok(Table1 { x, y })
    }

    /// A table that is `v` everywhere. `v` is not checked (use [`Table1::new`] for user data).
    pub fn constant(v: f64) -> Self {
        Table1 {
            x: vec![0.0],
            y: vec![v],
        }
    }

    /// Value at `x`: linear interpolation, clamped to the end values outside the grid.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> f64 {
        let (i, j, t) = locate(&self.x, x);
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
        Ok(Table2 {
            rows,
            cols,
            values: flat,
        })
    }

    /// Where `(row, col)` falls in the grid, clamped: reusable by `eval_cell` on every table
    /// with the same grids (one search for several coefficients).
    #[inline]
    pub fn cell(&self, row: f64, col: f64) -> Cell {
        let (r0, r1, tr) = locate(&self.rows, row);
        let (c0, c1, tc) = locate(&self.cols, col);
        Cell {
            r0,
            r1,
            tr,
            c0,
            c1,
            tc,
        }
    }

    /// Bilinear value at a cell found by `cell` on a table with the same grids.
    #[inline]
    pub fn eval_cell(&self, cell: &Cell) -> f64 {
        let nc = self.cols.len();
        let v = |r: usize, c: usize| self.values.get(r * nc + c).copied().unwrap_or(f64::NAN);
        lerp(
            lerp(v(cell.r0, cell.c0), v(cell.r0, cell.c1), cell.tc),
            lerp(v(cell.r1, cell.c0), v(cell.r1, cell.c1), cell.tc),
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
        let (r0, r1, tr) = locate(&self.rows, row);
        let (c0, c1, tc) = locate(&self.cols, col);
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
        }
    }
}

/// A located grid cell of a `Table2` (indices and interpolation weights).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    r0: usize,
    r1: usize,
    tr: f64,
    c0: usize,
    c1: usize,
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
