//! Whether a run's load is steady over its window: the depth-averaged pressure over the
//! window's first and second halves in time, and their change measured against the
//! halves' standard errors.
//!
//! A window mean stands for "the" load only if the load is steady over it. In walls mode
//! the jam in front of the pylon is squeezed as the upstream wall approaches, so the load
//! can climb through the window; this is the check that says so, run by run.

use super::analysis::{depth_average, Run};

/// How many combined standard errors the halves may differ by before the run is said
/// to drift.
pub const DRIFT_Z: f64 = 2.0;

/// A run's load over the window's two halves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steadiness {
    /// Depth-averaged pressure p̄ over the first and the second half, Pa.
    pub pressure_pa: [f64; 2],
    /// Standard error of each, Pa (the rule of SE(p̄), with each half's samples).
    pub standard_error_pa: [f64; 2],
}

impl Steadiness {
    /// The change from the first half to the second over the combined standard error
    /// √(SE₁² + SE₂²); infinite when the halves differ and both errors are 0, NaN when
    /// they agree exactly with no error.
    #[must_use]
    pub fn z(&self) -> f64 {
        let [a, b] = self.pressure_pa;
        let [sa, sb] = self.standard_error_pa;
        (b - a) / sa.hypot(sb)
    }

    /// The change from the first half to the second, relative to the first.
    #[must_use]
    pub fn change(&self) -> f64 {
        let [a, b] = self.pressure_pa;
        (b - a) / a.abs()
    }

    /// Whether the halves differ by more than [`DRIFT_Z`] combined standard errors.
    #[must_use]
    pub fn drifts(&self) -> bool {
        self.z().abs() > DRIFT_Z
    }
}

/// The run's halves, over the same cells as its p̄: None when the run is not usable or
/// a cell has no halves (a summary from before they were recorded).
#[must_use]
pub fn of(run: &Run) -> Option<Steadiness> {
    if !run.usable() || run.heights.is_empty() {
        return None;
    }
    let halves: Option<Vec<_>> = run.heights.iter().map(|h| h.halves).collect();
    let halves = halves?;
    let over = |i: usize| {
        depth_average(
            halves
                .iter()
                .map(|h| (h[i].pressure_mean_pa, h[i].standard_error_pa)),
        )
    };
    let (first, second) = (over(0), over(1));
    Some(Steadiness {
        pressure_pa: [first.0, second.0],
        standard_error_pa: [first.1, second.1],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::analysis::HalfCell;
    use crate::study::facts::Profile;
    use crate::study::fixture::run;

    fn with_halves(cells: &[(f64, [f64; 2], f64)]) -> Run {
        let mut r = run(
            "a",
            Profile::Plug,
            4.0,
            0.0,
            &cells
                .iter()
                .map(|c| (c.0, 0.5 * (c.1[0] + c.1[1])))
                .collect::<Vec<_>>(),
        );
        for (h, c) in r.heights.iter_mut().zip(cells) {
            h.halves = Some(c.1.map(|p| HalfCell {
                pressure_mean_pa: p,
                standard_error_pa: c.2,
            }));
        }
        r
    }

    #[test]
    fn a_load_that_climbs_beyond_its_errors_drifts() {
        // p̄ 15 → 25 kPa; SE of each half's p̄ = √(2·2000²)/2 = 1414 Pa; z = 1e4/2000 = 5
        let r = with_halves(&[(0.5, [10e3, 20e3], 2e3), (1.5, [20e3, 30e3], 2e3)]);
        let s = of(&r).expect("halves");
        assert_eq!(s.pressure_pa, [15e3, 25e3]);
        assert!((s.standard_error_pa[0] - 2f64.sqrt() * 1e3).abs() < 1e-9);
        assert!((s.z() - 5.0).abs() < 1e-9, "{}", s.z());
        assert!((s.change() - 2.0 / 3.0).abs() < 1e-12);
        assert!(s.drifts());
    }

    #[test]
    fn a_change_inside_the_errors_is_steady() {
        // the same change with errors 4 × larger: z = 1.25
        let r = with_halves(&[(0.5, [10e3, 20e3], 8e3), (1.5, [20e3, 30e3], 8e3)]);
        let s = of(&r).expect("halves");
        assert!((s.z() - 1.25).abs() < 1e-9, "{}", s.z());
        assert!(!s.drifts());
        // a falling load drifts too
        let r = with_halves(&[(0.5, [30e3, 10e3], 2e3)]);
        assert!(of(&r).expect("halves").drifts());
    }

    #[test]
    fn a_cell_without_halves_leaves_the_run_out() {
        let mut r = with_halves(&[(0.5, [10e3, 20e3], 2e3), (1.5, [20e3, 30e3], 2e3)]);
        r.heights[1].halves = None;
        assert_eq!(of(&r), None);
        let r = run("b", Profile::Plug, 4.0, 0.0, &[(0.5, 1e3)]);
        assert_eq!(of(&r), None, "summaries from before the halves");
    }
}
