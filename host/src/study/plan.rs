//! The plan view at mid-height around the pylon (the reference study's Figs 5a, 6b–c,
//! 7b–c), from a case's `plan_view.csv` (the window-averaged velocity on a plan grid) and
//! `plan_chains.csv` (the contacts of the mid-height slab at the end of the run), both
//! written by `sionne run --plan-view/--plan-chains` (`crate::pylon::plan_view`).
//!
//! **Mobilized domain in plan** at threshold t: the plan is cut into square cells of
//! [`OUTLINE_CELL_RADII`] mean radii; a cell's force is the median normal force of the
//! contacts whose midpoint lies in it (a cell without contacts has none); the domain is the
//! set of cells whose force exceeds t × the run's median contact force
//! (`contact_force_median_n`, the control volume's, averaged over the window) and that are
//! connected (edge to edge) to a cell touching the pylon's upstream face (the wedge, from
//! one cell upstream of the tip to the end of the wedge, across the pylon's width). Its
//! outline is that of the flow's domain, not of the pylon: the cells enclosed by the domain
//! (weaker ones inside it) are filled, and the outline is the cell edges between the filled
//! domain and the flow outside it — edges against a cell whose centre lies inside the
//! pylon's plan are left out, since there the domain ends at the pylon (drawn in grey).
//! Its standoff in plan is the furthest upstream extent from the leading edge. It is one snapshot (the end of the
//! run), where the standoff of the report's table is from the time-averaged streamwise
//! profile: the shape is what the plan adds (circular upstream, or pushed downstream as
//! a bow wave), not a second measurement of the distance.

use super::error::{StudyError, TableFault, TableProblem};
use super::facts::Outline;
use super::load::Chain;
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::Path;

/// Side of an outline cell over the mean particle radius.
pub const OUTLINE_CELL_RADII: f64 = 4.0;

/// One cell of the plan velocity field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityCell {
    /// Cell centre, streamwise, m (scene coordinates).
    pub x_m: f64,
    /// Cell centre, across, m (scene coordinates).
    pub y_m: f64,
    /// Mean streamwise velocity, m/s (None: no particle was seen there).
    pub u_mps: Option<f64>,
    /// Mean velocity across, m/s (None: no particle was seen there).
    pub v_mps: Option<f64>,
    /// Particle velocities averaged.
    pub samples: u64,
}

/// Read a case's `plan_view.csv` (`x_m,y_m,u_mps,v_mps,samples`, columns by name; empty
/// u and v where no particle was seen). `Ok(None)` when the file is not there.
///
/// # Errors
///
/// One line naming the file and line when it is there but not such a table.
pub fn velocity_field(dir: &Path, case: &str) -> Result<Option<Vec<VelocityCell>>, StudyError> {
    let path = dir.join("cases").join(case).join("plan_view.csv");
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).map_err(|source| StudyError::File {
        path: path.clone(),
        doing: "cannot read",
        source,
    })?;
    parse_velocity(&text).map(Some).map_err(|f| f.of(path))
}

/// The rows of a `plan_view.csv` text (the caller names the file).
///
/// # Errors
///
/// A missing column or a field that is not a number.
pub fn parse_velocity(text: &str) -> Result<Vec<VelocityCell>, TableFault> {
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = match lines.next() {
        Some((_, h)) => h.split(',').map(str::trim).collect(),
        None => return Err(TableFault::file(TableProblem::NoHeader)),
    };
    let mut col = [0usize; 5];
    for (c, name) in col
        .iter_mut()
        .zip(["x_m", "y_m", "u_mps", "v_mps", "samples"])
    {
        *c = header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| TableFault::file(TableProblem::NoColumn(name)))?;
    }
    let mut out = Vec::new();
    for (k, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let bad = || TableFault::line(k + 1, TableProblem::ExpectedFields(header.len()));
        let field = |c: usize| fields.get(c).copied().ok_or_else(bad);
        let number = |c: usize| field(c)?.parse::<f64>().map_err(|_| bad());
        let optional = |c: usize| -> Result<Option<f64>, TableFault> {
            let f = field(c)?;
            if f.is_empty() {
                Ok(None)
            } else {
                f.parse().map(Some).map_err(|_| bad())
            }
        };
        out.push(VelocityCell {
            x_m: number(col[0])?,
            y_m: number(col[1])?,
            u_mps: optional(col[2])?,
            v_mps: optional(col[3])?,
            samples: field(col[4])?.parse().map_err(|_| bad())?,
        });
    }
    Ok(out)
}

/// The mobilized domain in plan (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanDomain {
    /// Threshold, × the median force.
    pub threshold: f64,
    /// Outline cell side, m.
    pub cell_m: f64,
    /// The domain's cells, as (i, j) with the cell [x0 + i·c, x0 + (i+1)·c) × [y0 + j·c, …).
    pub cells: BTreeSet<(i64, i64)>,
    /// The grid's origin (x0, y0), m (scene coordinates).
    pub origin: [f64; 2],
    /// Furthest upstream extent from the leading edge, m (0 when empty).
    pub standoff_m: f64,
    /// The grid cells whose centre lies inside the pylon's plan, over the domain's extent.
    pub solid: BTreeSet<(i64, i64)>,
    /// Whether the domain reaches the most upstream cell that has contacts: it is cut by
    /// the end of the data (the drive wall in walls mode, or the plan's upstream end), and
    /// its standoff in plan is a lower bound.
    pub cut_upstream: bool,
}

impl PlanDomain {
    /// The domain with the cells it encloses (module docs): every cell that is neither in
    /// the domain nor inside the pylon and that cannot reach the edge of the domain's
    /// bounding box (one cell beyond it) through such cells is added.
    #[must_use]
    pub fn filled(&self) -> BTreeSet<(i64, i64)> {
        let mut out = self.cells.clone();
        let Some(((i0, i1), (j0, j1))) = bounds_with_margin(&self.cells) else {
            return out;
        };
        let open = |c: &(i64, i64)| !self.cells.contains(c) && !self.solid.contains(c);
        let mut outside = BTreeSet::new();
        let mut queue: VecDeque<(i64, i64)> = (i0..=i1)
            .flat_map(|i| [(i, j0), (i, j1)])
            .chain((j0..=j1).flat_map(|j| [(i0, j), (i1, j)]))
            .filter(|c| open(c))
            .collect();
        while let Some(c) = queue.pop_front() {
            if !outside.insert(c) {
                continue;
            }
            for d in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
                let n = (c.0 + d.0, c.1 + d.1);
                if (i0..=i1).contains(&n.0)
                    && (j0..=j1).contains(&n.1)
                    && open(&n)
                    && !outside.contains(&n)
                {
                    queue.push_back(n);
                }
            }
        }
        for i in i0..=i1 {
            for j in j0..=j1 {
                if open(&(i, j)) && !outside.contains(&(i, j)) {
                    out.insert((i, j));
                }
            }
        }
        out
    }

    /// The outline (module docs): every cell edge between the filled domain and a cell of
    /// the flow outside it, as ((x0, y0), (x1, y1)) in scene coordinates, m.
    #[must_use]
    pub fn outline(&self) -> Vec<((f64, f64), (f64, f64))> {
        let c = self.cell_m;
        let at = |i: i64, j: i64| (self.origin[0] + i as f64 * c, self.origin[1] + j as f64 * c);
        let filled = self.filled();
        let mut edges = Vec::new();
        for &(i, j) in &filled {
            let out = |di: i64, dj: i64| {
                let n = (i + di, j + dj);
                !filled.contains(&n) && !self.solid.contains(&n)
            };
            if out(-1, 0) {
                edges.push((at(i, j), at(i, j + 1)));
            }
            if out(1, 0) {
                edges.push((at(i + 1, j), at(i + 1, j + 1)));
            }
            if out(0, -1) {
                edges.push((at(i, j), at(i + 1, j)));
            }
            if out(0, 1) {
                edges.push((at(i, j + 1), at(i + 1, j + 1)));
            }
        }
        edges
    }
}

/// The bounding box of `cells` grown by one cell on every side, as ((i0, i1), (j0, j1)),
/// both ends in it (None without cells).
fn bounds_with_margin(cells: &BTreeSet<(i64, i64)>) -> Option<((i64, i64), (i64, i64))> {
    let (i0, i1) = (
        cells.iter().map(|c| c.0).min()?,
        cells.iter().map(|c| c.0).max()?,
    );
    let (j0, j1) = (
        cells.iter().map(|c| c.1).min()?,
        cells.iter().map(|c| c.1).max()?,
    );
    Some(((i0 - 1, i1 + 1), (j0 - 1, j1 + 1)))
}

/// The mobilized domain in plan of the contacts `chains` of a run whose median contact
/// force is `median_n` (N), at `threshold` × it, around the pylon `outline`, with outline
/// cells of `cell_m` (m). None without contacts or without a positive median.
#[must_use]
pub fn mobilized(
    chains: &[Chain],
    median_n: f64,
    threshold: f64,
    outline: &Outline,
    cell_m: f64,
) -> Option<PlanDomain> {
    if chains.is_empty()
        || !(median_n.is_finite() && median_n > 0.0)
        || cell_m.is_nan()
        || cell_m <= 0.0
    {
        return None;
    }
    let nose = outline.leading_edge_m;
    // cells aligned so that one edge of the grid is the leading edge
    let origin = [nose, outline.centre_y_m];
    let index = |x: f64, y: f64| {
        (
            ((x - origin[0]) / cell_m).floor() as i64,
            ((y - origin[1]) / cell_m).floor() as i64,
        )
    };
    let mut forces: BTreeMap<(i64, i64), Vec<f64>> = BTreeMap::new();
    for c in chains {
        let (x, y) = (0.5 * (c.from[0] + c.to[0]), 0.5 * (c.from[1] + c.to[1]));
        if x.is_finite() && y.is_finite() && c.force_n.is_finite() {
            forces.entry(index(x, y)).or_default().push(c.force_n.abs());
        }
    }
    let first_column = forces.keys().map(|k| k.0).min();
    let level = threshold * median_n;
    let strong: BTreeSet<(i64, i64)> = forces
        .into_iter()
        .filter_map(|(k, mut f)| {
            f.sort_by(f64::total_cmp);
            (f[f.len() / 2] > level).then_some(k)
        })
        .collect();
    // seeds: the cells touching the wedge, from one cell upstream of the tip to its end
    let half = 0.5 * outline.width_m;
    let (i_lo, _) = index(nose - 0.5 * cell_m, 0.0);
    let (i_hi, _) = index(nose + outline.wedge_depth_m.max(0.5 * cell_m), 0.0);
    let (_, j_lo) = index(0.0, origin[1] - half);
    let (_, j_hi) = index(0.0, origin[1] + half - 1e-9);
    let mut cells = BTreeSet::new();
    let mut queue: VecDeque<(i64, i64)> = strong
        .iter()
        .filter(|&&(i, j)| (i_lo..=i_hi).contains(&i) && (j_lo..=j_hi).contains(&j))
        .copied()
        .collect();
    // upstream of the pylon and beside it, not behind its back
    let back = index(nose + outline.length_m, 0.0).0;
    while let Some(k) = queue.pop_front() {
        if k.0 > back || !cells.insert(k) {
            continue;
        }
        for d in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
            let n = (k.0 + d.0, k.1 + d.1);
            if strong.contains(&n) && !cells.contains(&n) {
                queue.push_back(n);
            }
        }
    }
    let standoff_m = cells
        .iter()
        .map(|&(i, _)| -(i as f64) * cell_m)
        .fold(0.0, f64::max);
    let centre = |i: i64, j: i64| {
        (
            origin[0] + (i as f64 + 0.5) * cell_m,
            origin[1] + (j as f64 + 0.5) * cell_m,
        )
    };
    // without cells, the box of the cell at the origin
    let ((a0, a1), (b0, b1)) = bounds_with_margin(&cells).unwrap_or(((-1, 1), (-1, 1)));
    let solid = (a0..=a1)
        .flat_map(|i| (b0..=b1).map(move |j| (i, j)))
        .filter(|&(i, j)| {
            let (x, y) = centre(i, j);
            outline.contains(x, y)
        })
        .collect();
    let cut_upstream = cells
        .iter()
        .map(|c| c.0)
        .min()
        .is_some_and(|i| Some(i) == first_column);
    Some(PlanDomain {
        threshold,
        cell_m,
        cells,
        origin,
        standoff_m,
        solid,
        cut_upstream,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pylon with its tip at x = 5 m on the centre line y = 1 m: a 0.3 m deep wedge,
    /// 0.6 m wide, 1 m long.
    fn pylon() -> Outline {
        Outline {
            leading_edge_m: 5.0,
            length_m: 1.0,
            wedge_depth_m: 0.3,
            width_m: 0.6,
            centre_y_m: 1.0,
        }
    }

    fn contact(x: f64, y: f64, f: f64) -> Chain {
        Chain {
            from: [x - 0.01, y, 1.0],
            to: [x + 0.01, y, 1.0],
            force_n: f,
        }
    }

    #[test]
    fn the_domain_grows_from_the_wedge_and_stops_at_weak_cells() {
        let outline = pylon();
        // strong contacts in the two cells upstream of the tip just beside the centre line
        // (clear of the wedge's faces), a weak one further up, and a strong isolated one far
        // upstream
        let chains = [
            contact(4.95, 1.15, 10.0),
            contact(4.85, 1.15, 10.0),
            contact(4.75, 1.15, 1.0),
            contact(4.65, 1.15, 10.0),
            contact(4.0, 1.15, 10.0),
        ];
        let d = mobilized(&chains, 1.0, 2.0, &outline, 0.1).unwrap();
        assert_eq!(d.cells.len(), 2, "{:?}", d.cells);
        assert!((d.standoff_m - 0.2).abs() < 1e-9, "{}", d.standoff_m);
        assert!(!d.cut_upstream, "contacts reach further upstream");
        // a 2-cell row has 6 outline edges
        assert_eq!(d.outline().len(), 6);
        assert!(mobilized(&chains, 0.0, 2.0, &outline, 0.1).is_none());
        assert_eq!(
            mobilized(&chains, 1.0, 20.0, &outline, 0.1)
                .unwrap()
                .standoff_m,
            0.0
        );
    }

    #[test]
    fn the_outline_is_the_flow_domain_s_with_its_holes_filled_and_not_the_pylon_s() {
        let outline = pylon();
        // a strong ring of cells 0.1 m upstream of the tip to 0.4 m, across ±0.4 m, and
        // strong cells beside the wedge down to its end; one weak cell inside the ring
        let mut chains = Vec::new();
        for i in -4..3 {
            for j in -4..4 {
                let (x, y) = (
                    5.0 + (f64::from(i) + 0.5) * 0.1,
                    1.0 + (f64::from(j) + 0.5) * 0.1,
                );
                if outline.contains(x, y) {
                    continue;
                }
                let weak = i == -2 && j == 0;
                chains.push(contact(x, y, if weak { 1.0 } else { 10.0 }));
            }
        }
        let d = mobilized(&chains, 1.0, 2.0, &outline, 0.1).unwrap();
        assert!(
            !d.cells.contains(&(-2, 0)),
            "the weak cell is not in the domain"
        );
        assert!(d.filled().contains(&(-2, 0)), "but the outline fills it");
        assert!((d.standoff_m - 0.4).abs() < 1e-9, "{}", d.standoff_m);
        assert!(
            d.cut_upstream,
            "the domain reaches the first column of contacts"
        );
        let edges = d.outline();
        // no edge runs inside the pylon or along its wedge faces
        for &((x0, y0), (x1, y1)) in &edges {
            let (mx, my) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
            let probe = |dx: f64, dy: f64| outline.contains(mx + dx, my + dy);
            let against_pylon =
                probe(0.05, 0.0) || probe(-0.05, 0.0) || probe(0.0, 0.05) || probe(0.0, -0.05);
            assert!(
                !against_pylon,
                "an edge along the pylon: {:?}",
                ((x0, y0), (x1, y1))
            );
        }
        // the domain's outer boundary: upstream (8 cells across), the two sides (4 cells
        // upstream of the tip and 3 beside the wedge), and the downstream ends beside it
        let upstream = edges
            .iter()
            .filter(|e| (e.0 .0 - 4.6).abs() < 1e-9 && (e.1 .0 - 4.6).abs() < 1e-9)
            .count();
        assert_eq!(upstream, 8, "{edges:?}");
    }

    #[test]
    fn the_box_of_the_cells_has_one_cell_of_margin_and_none_without_cells() {
        let cells: BTreeSet<(i64, i64)> = [(-3, 2), (0, -1), (1, 0)].into_iter().collect();
        assert_eq!(bounds_with_margin(&cells), Some(((-4, 2), (-2, 3))));
        assert_eq!(bounds_with_margin(&BTreeSet::new()), None);
        let o = pylon();
        assert!(o.contains(5.5, 1.0) && o.contains(5.35, 1.29));
        assert!(!o.contains(4.99, 1.0) && !o.contains(5.1, 1.2) && !o.contains(6.01, 1.0));
    }

    #[test]
    fn velocity_rows_with_empty_cells() {
        let rows =
            parse_velocity("x_m,y_m,u_mps,v_mps,samples\n1,2,3.5,-0.5,4\n1,2.1,,,0\n").unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].u_mps, Some(3.5));
        assert_eq!(rows[1].u_mps, None);
        assert_eq!(rows[1].samples, 0);
        let e = parse_velocity("x_m,y_m\n").unwrap_err();
        assert_eq!(e, TableFault::file(TableProblem::NoColumn("u_mps")));
        let e = parse_velocity("x_m,y_m,u_mps,v_mps,samples\n1,x,,,0\n").unwrap_err();
        assert_eq!(e, TableFault::line(2, TableProblem::ExpectedFields(5)));
    }
}
