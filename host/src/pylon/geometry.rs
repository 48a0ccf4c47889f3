//! Geometry of the pylon scene: the prism, the walls of each mode, the domains, the
//! generator's fill region, the cells and the probes. Coordinates: x streamwise, y across
//! (periodic, the pylon in the middle), z up from the floor.

use super::{Mode, ProfileKind, PylonScene};
use sionne_kernel::{Forcing, PressureCell, Profile, Real, VelocityProbe, Wall, MAX_WALLS};

/// Packing fraction assumed when sizing the generated packing (a random packing of
/// frictional spheres settles at 0.55–0.64; the excess above the flow height is cut).
const ASSUMED_FRACTION: f64 = 0.60;
/// The generator's lattice pitch over the largest radius (see `packing`).
const PITCH_OVER_RMAX: f64 = 2.1;

/// A box, with periodic axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Box3 {
    /// Lower corner, m.
    pub lo: [f64; 3],
    /// Upper corner, m.
    pub hi: [f64; 3],
    /// Periodic axes.
    pub periodic: [bool; 3],
}

/// Where the generator puts the particles before settling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FillRegion {
    /// Lower corner, m.
    pub lo: [f64; 3],
    /// Upper corner, m.
    pub hi: [f64; 3],
    /// Number of particles to generate (bottom layers first).
    pub count: usize,
}

/// Centre line of the width, m.
#[must_use]
pub fn center_y(s: &PylonScene) -> f64 {
    0.5 * s.flow.width
}

/// Target side of a settling tile, m.
const TILE_SIDE: f64 = 2.0;

/// The packing settles in a periodic tile that the flow's footprint is a whole number of
/// times, then is repeated: `n[a]` tiles of `size[a]` m along x and y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tile {
    /// Tiles along x and y.
    pub n: [usize; 2],
    /// Tile size along x and y, m.
    pub size: [f64; 2],
}

/// The settling tile of the scene: about 2 m a side, dividing the length and the width.
#[must_use]
pub fn tile(s: &PylonScene) -> Tile {
    let n = [s.flow.length, s.flow.width].map(|l| ((l / TILE_SIDE).round() as usize).max(1));
    Tile {
        n,
        size: [s.flow.length / n[0] as f64, s.flow.width / n[1] as f64],
    }
}

/// The generator's region (one tile) and particle count for the flow height.
#[must_use]
pub fn fill_region(s: &PylonScene) -> FillRegion {
    let g = &s.grains;
    let t = tile(s);
    let (mu, sd) = (g.radius_mean, g.radius_std);
    let mean_volume = 4.0 / 3.0 * std::f64::consts::PI * (mu * mu * mu + 3.0 * mu * sd * sd);
    let volume = t.size[0] * t.size[1] * s.flow.height;
    let count = (g.fill * ASSUMED_FRACTION * volume / mean_volume).ceil() as usize;
    let pitch = PITCH_OVER_RMAX * g.radius_max;
    let per_layer = (t.size[0] / pitch).floor().max(1.0) * (t.size[1] / pitch).floor().max(1.0);
    let layers = (count as f64 / per_layer).ceil() + 1.0;
    FillRegion {
        lo: [0.0, 0.0, 0.0],
        hi: [t.size[0], t.size[1], layers * pitch],
        count,
    }
}

/// The box a tile settles in: periodic in x and y, a floor, open above.
#[must_use]
pub fn settle_domain(s: &PylonScene, fill: &FillRegion) -> Box3 {
    let t = tile(s);
    Box3 {
        lo: [0.0, 0.0, 0.0],
        hi: [t.size[0], t.size[1], fill.hi[2] + 1.0],
        periodic: [true, true, false],
    }
}

/// Signed distance of (x, y) from the pylon's cross-section, m (negative inside).
#[must_use]
pub fn distance_to_pylon(s: &PylonScene, p: [f64; 2]) -> f64 {
    let c = pylon_corners(s);
    let n = c.len();
    let mut outside = f64::INFINITY;
    let mut inside = f64::NEG_INFINITY;
    let mut any_out = false;
    for k in 0..n {
        let (a, b) = (c[k], c[(k + 1) % n]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = (ex * ex + ey * ey).sqrt();
        let (rx, ry) = (p[0] - a[0], p[1] - a[1]);
        let side = (rx * ey - ry * ex) / len; // > 0 outside (counter-clockwise polygon)
        inside = inside.max(side);
        if side > 0.0 {
            any_out = true;
            let t = ((rx * ex + ry * ey) / (len * len)).clamp(0.0, 1.0);
            let (dx, dy) = (rx - t * ex, ry - t * ey);
            outside = outside.min((dx * dx + dy * dy).sqrt());
        }
    }
    if any_out {
        outside
    } else {
        inside
    }
}

/// The room above the flow for the run-up and the start splash at the pylon, m: 2u²/g
/// (u the surface velocity, g the downward component of the scene's gravity),
/// the height of a grain thrown straight up at 2·U, at least a metre. A start at full
/// speed (`flow.ramp_time = 0`) throws grains up at up to 1.5 U in a small recirculating
/// box; in walls mode with cohesion the jam throws them up at up to 1.75 U (1.9 U in all),
/// with a ramped start too (docs/where-the-method-fails.md, "A start at full speed splashes"). The room costs no
/// work: the grid spans only the particles (the cell table is reserved for the whole
/// domain, 4 bytes a cell).
#[must_use]
pub fn headroom(s: &PylonScene) -> f64 {
    let u = surface_velocity(s);
    (2.0 * u * u / s.gravity_down_mps2).max(1.0)
}

/// The box of the flow phase lasting `duration` (s): in walls mode the snow travels
/// downstream with the walls; above the flow there is [`headroom`]. The grid only spans
/// where particles are, so empty room costs nothing.
#[must_use]
pub fn flow_domain(s: &PylonScene, duration: f64) -> Box3 {
    let u = surface_velocity(s);
    let z_hi = s.flow.height + headroom(s);
    match s.flow.mode {
        Mode::Walls => Box3 {
            lo: [-0.5, 0.0, 0.0],
            hi: [s.flow.length + u * duration + 2.0, s.flow.width, z_hi],
            periodic: [false, true, false],
        },
        Mode::Recirculating => Box3 {
            lo: [0.0, 0.0, 0.0],
            hi: [s.flow.length, s.flow.width, z_hi],
            periodic: [true, true, false],
        },
    }
}

/// The pylon's cross-section, counter-clockwise: the wedge tip (leading edge) at
/// x = `pylon.x`, the wedge faces to the full width, then the straight body.
#[must_use]
pub fn pylon_corners(s: &PylonScene) -> Vec<[f64; 2]> {
    let p = &s.pylon;
    let (yc, half) = (center_y(s), 0.5 * p.width);
    let depth = wedge_depth(s);
    let back = p.x + depth + p.length;
    if depth <= 1e-9 {
        return vec![
            [p.x, yc - half],
            [back, yc - half],
            [back, yc + half],
            [p.x, yc + half],
        ];
    }
    vec![
        [p.x, yc],
        [p.x + depth, yc - half],
        [back, yc - half],
        [back, yc + half],
        [p.x + depth, yc + half],
    ]
}

/// Streamwise depth of the wedge, m (0 for a flat face).
#[must_use]
pub fn wedge_depth(s: &PylonScene) -> f64 {
    let a = s.pylon.wedge_half_angle_deg;
    if a >= 89.999 {
        0.0
    } else {
        0.5 * s.pylon.width / a.to_radians().tan()
    }
}

/// The imposed profile for the kernel: `[flow] velocity` v is the depth average (plug:
/// u = v; shear: u(z) = 2v·z/h, so 2v at the surface).
#[must_use]
pub fn profile(s: &PylonScene) -> Profile {
    match s.flow.profile {
        ProfileKind::Plug => Profile::Plug {
            velocity: s.flow.velocity as Real,
        },
        ProfileKind::Shear => Profile::Shear {
            surface_velocity: surface_velocity(s) as Real,
            height: s.flow.height as Real,
        },
    }
}

/// The imposed velocity at the flow surface, the profile's fastest, m/s (plug: v;
/// shear: 2v).
#[must_use]
pub fn surface_velocity(s: &PylonScene) -> f64 {
    match s.flow.profile {
        ProfileKind::Plug => s.flow.velocity,
        ProfileKind::Shear => 2.0 * s.flow.velocity,
    }
}

/// u(z) of the scene in f64, m/s (its depth average over 0 … h is `[flow] velocity`).
#[must_use]
pub fn velocity_at(s: &PylonScene, z: f64) -> f64 {
    match s.flow.profile {
        ProfileKind::Plug => s.flow.velocity,
        ProfileKind::Shear => surface_velocity(s) * (z / s.flow.height).clamp(0.0, 1.0),
    }
}

/// Why the walls of a pylon scene cannot be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallsError {
    /// Shear flow in walls mode: more segments than the kernel's wall table holds.
    Segments {
        /// The segment height, m.
        height: f64,
        /// The segments it gives.
        count: usize,
        /// The segments that fit.
        max: usize,
    },
    /// The kernel refused the pylon's prism (not convex in its arithmetic).
    Prism(sionne_kernel::Error),
}

impl std::fmt::Display for WallsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            WallsError::Segments { height, count, max } => write!(
                f,
                "{height} m gives {count} wall segments over the flow height; at most {max} fit \
                 (the kernel's wall table): raise [flow] segment_height"
            ),
            WallsError::Prism(_) => f.write_str(
                "the pylon's cross-section is not a convex polygon in the kernel's arithmetic \
                 (too narrow or too short for its position): make the pylon wider or longer",
            ),
        }
    }
}

impl From<WallsError> for String {
    fn from(e: WallsError) -> String {
        e.to_string()
    }
}

/// Cells that fit between `[sensors] lowest` and the flow height at `[sensors] spacing`
/// (saturating: a spacing of 1e-300 m gives `usize::MAX`).
#[must_use]
pub fn cells_below_surface(s: &PylonScene) -> usize {
    let sn = &s.sensors;
    (((s.flow.height - sn.lowest) / sn.spacing).floor() as usize).saturating_add(1)
}

/// The walls and the index of the pylon among them. The floor is first, the pylon last;
/// in walls mode the ends in between — moving with the profile when `moving`, at rest
/// while the packing settles: both ends for plug flow, the upstream one (in segments)
/// for shear flow.
///
/// # Errors
///
/// When the segments do not fit in the kernel's wall table.
pub fn walls(s: &PylonScene, moving: bool) -> Result<(Vec<Wall>, usize), WallsError> {
    let mut walls = vec![Wall::floor(0.0)];
    if s.flow.mode == Mode::Walls {
        let l = s.flow.length as Real;
        let ends = [
            ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
            ([l, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ];
        match s.flow.profile {
            ProfileKind::Plug => {
                let u = if moving { s.flow.velocity as Real } else { 0.0 };
                for (point, normal) in ends {
                    walls.push(Wall::plane(point, normal).moving([u, 0.0, 0.0]));
                }
            }
            ProfileKind::Shear => {
                let n = (s.flow.height / s.flow.segment_height).ceil().max(1.0) as usize;
                if n.saturating_add(2) > MAX_WALLS {
                    return Err(WallsError::Segments {
                        height: s.flow.segment_height,
                        count: n,
                        max: MAX_WALLS - 2,
                    });
                }
                // Only the upstream end: downstream, segments of different speeds would
                // hold back the faster layers; the outflow is left open (the domain
                // reaches U·duration beyond it).
                for (point, normal) in &ends[..1] {
                    let (point, normal) = (*point, *normal);
                    for k in 0..n {
                        let lo = k as f64 * s.flow.segment_height;
                        let hi = if k + 1 == n {
                            f64::INFINITY
                        } else {
                            lo + s.flow.segment_height
                        };
                        let mid = (lo + 0.5 * s.flow.segment_height).min(s.flow.height);
                        let u = if moving {
                            velocity_at(s, mid) as Real
                        } else {
                            0.0
                        };
                        walls.push(
                            Wall::segment(point, normal, [lo as Real, hi as Real])
                                .moving([u, 0.0, 0.0]),
                        );
                    }
                }
            }
        }
    }
    let corners: Vec<[Real; 2]> = pylon_corners(s)
        .iter()
        .map(|c| [c[0] as Real, c[1] as Real])
        .collect();
    let pylon = Wall::prism(&corners).map_err(WallsError::Prism)?;
    walls.push(pylon);
    Ok((walls.clone(), walls.len() - 1))
}

/// The forcing band of the recirculating mode (none in walls mode).
#[must_use]
pub fn forcing(s: &PylonScene) -> Option<Forcing> {
    (s.flow.mode == Mode::Recirculating).then(|| Forcing {
        x_range: [0.0, s.flow.forcing_length as Real],
        profile: profile(s),
        relaxation_time: s.flow.forcing_time as Real,
        vertical: false,
    })
}

/// Distance per unit of full velocity travelled by the drive at `t` s after the flow
/// start, s (the ramp of [`super::FlowSpec::ramp_time`]).
#[must_use]
pub fn drive_travel(s: &PylonScene, t: f64) -> f64 {
    let r = s.flow.ramp_time;
    if r <= 0.0 || t >= r {
        t - 0.5 * r
    } else {
        0.5 * t * t / r
    }
}

/// The drag of the settling phase: every velocity relaxed to zero in `settle_drag_time`.
#[must_use]
pub fn settle_drag(s: &PylonScene) -> Forcing {
    Forcing {
        x_range: [Real::NEG_INFINITY, Real::INFINITY],
        profile: Profile::Plug { velocity: 0.0 },
        relaxation_time: s.flow.settle_drag_time as Real,
        vertical: true,
    }
}

/// Heights of the cells, m.
#[must_use]
pub fn cell_heights(s: &PylonScene) -> Vec<f64> {
    let sn = &s.sensors;
    let n = sn
        .count
        .unwrap_or_else(|| cells_below_surface(s))
        .min(sionne_kernel::MAX_CELLS);
    (0..n).map(|k| sn.lowest + k as f64 * sn.spacing).collect()
}

/// Centre of the cell at height `z` on the pylon's upstream face, m.
#[must_use]
pub fn cell_center(s: &PylonScene, z: f64) -> [f64; 3] {
    let off = s.sensors.cell_offset;
    let depth = wedge_depth(s);
    let x = if depth > 0.0 {
        s.pylon.x + off.abs() * depth / (0.5 * s.pylon.width)
    } else {
        s.pylon.x
    };
    [x, center_y(s) + off, z]
}

/// Outward normal of the face under the cell centre (the wedge bisector, −x, on the edge).
#[must_use]
pub fn cell_normal(s: &PylonScene) -> [f64; 3] {
    let off = s.sensors.cell_offset;
    let a = s.pylon.wedge_half_angle_deg.to_radians();
    if off == 0.0 || wedge_depth(s) == 0.0 {
        return [-1.0, 0.0, 0.0];
    }
    [-a.sin(), off.signum() * a.cos(), 0.0]
}

/// The pressure cells, one per height, on wall `pylon`.
#[must_use]
pub fn cells(s: &PylonScene, pylon: usize) -> Vec<PressureCell> {
    cell_heights(s)
        .iter()
        .map(|&z| PressureCell {
            wall: pylon as u8,
            center: cell_center(s, z).map(|c| c as Real),
            area: s.sensors.cell_area as Real,
        })
        .collect()
}

/// The velocity probes, one per cell height, just upstream of the leading edge.
#[must_use]
pub fn probes(s: &PylonScene) -> Vec<VelocityProbe> {
    let sn = &s.sensors;
    let x_hi = s.pylon.x - sn.probe_gap;
    let yc = center_y(s);
    cell_heights(s)
        .iter()
        .map(|&z| VelocityProbe {
            lo: [
                x_hi - sn.probe_length,
                yc - 0.5 * sn.probe_width,
                z - 0.5 * sn.probe_height,
            ]
            .map(|c| c as Real),
            hi: [x_hi, yc + 0.5 * sn.probe_width, z + 0.5 * sn.probe_height].map(|c| c as Real),
        })
        .collect()
}

/// Streamwise start of the undisturbed upstream flow at time `t` after the flow start,
/// m: behind the upstream wall (walls mode) or the forcing band (recirculating).
#[must_use]
pub fn upstream_start(s: &PylonScene, t: f64) -> f64 {
    match s.flow.mode {
        Mode::Walls => velocity_at(s, 0.5 * s.flow.height) * drive_travel(s, t),
        Mode::Recirculating => s.flow.forcing_length,
    }
}

/// The reference region's streamwise extent at time `t` after the flow start, m: from
/// 0.2 m downstream of the drive (the upstream wall or the forcing band) to 0.2 m upstream
/// of the pylon's leading edge; `None` when that is shorter than a grain diameter.
#[must_use]
pub fn reference_x(s: &PylonScene, t: f64) -> Option<(f64, f64)> {
    let x0 = upstream_start(s, t) + 0.2;
    let x1 = s.pylon.x - 0.2;
    (x1 - x0 >= 2.0 * s.grains.radius_max).then_some((x0, x1))
}

/// The approach-flow probes at time `t`: per cell height (in [`cell_heights`] order) two
/// boxes, `probe_height` tall, over the reference region's streamwise extent and the two
/// outer quarters of the width (the flow beside, not in front of, the pylon); empty when
/// the region is too short (see [`reference_x`]).
#[must_use]
pub fn approach_probes(s: &PylonScene, t: f64) -> Vec<VelocityProbe> {
    reference_x(s, t).map_or_else(Vec::new, |x| approach_probes_over(s, x))
}

/// The approach-flow probes of [`approach_probes`] over the streamwise extent
/// `(x0, x1)`, m (the reference region's, already known to the caller).
#[must_use]
pub fn approach_probes_over(s: &PylonScene, (x0, x1): (f64, f64)) -> Vec<VelocityProbe> {
    let (w, dz) = (s.flow.width, 0.5 * s.sensors.probe_height);
    cell_heights(s)
        .iter()
        .flat_map(|&z| {
            [(0.0, 0.25 * w), (0.75 * w, w)].map(|(y0, y1)| VelocityProbe {
                lo: [x0, y0, z - dz].map(|c| c as Real),
                hi: [x1, y1, z + dz].map(|c| c as Real),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mini() -> PylonScene {
        super::super::parse::preset("mini-plug").1
    }

    #[test]
    fn the_headroom_is_the_height_of_a_throw_at_twice_the_flow_speed() {
        let mut s = mini();
        s.flow.velocity = 8.0;
        // 2u²/g under the scene's gravity
        assert!((headroom(&s) - 128.0 / 9.81).abs() < 1e-12);
        s.gravity_down_mps2 = 1.62;
        assert!((headroom(&s) - 128.0 / 1.62).abs() < 1e-12);
        // at least a metre: 2·1²/9.81 = 0.2 m
        s.gravity_down_mps2 = 9.81;
        s.flow.velocity = 1.0;
        assert_eq!(headroom(&s), 1.0);
    }

    #[test]
    fn the_fill_scales_the_generated_count() {
        let mut s = mini();
        assert_eq!(s.grains.fill, 1.15, "the default");
        let base = fill_region(&s);
        s.grains.fill = 1.15 * 1.5;
        let more = fill_region(&s);
        // ceil() on both: within one particle of 1.5 times.
        let (b, m) = (base.count as f64, more.count as f64);
        assert!((m - 1.5 * b).abs() <= 1.5, "{m} against 1.5 × {b}");
        assert!(
            more.hi[2] > base.hi[2],
            "the region it is generated in grows too"
        );
    }

    #[test]
    fn the_wedge_is_counter_clockwise_with_its_tip_at_x() {
        let s = mini();
        let c = pylon_corners(&s);
        assert_eq!(c[0], [2.0, 0.9]);
        let area2: f64 = (0..c.len())
            .map(|k| {
                let (a, b) = (c[k], c[(k + 1) % c.len()]);
                a[0] * b[1] - b[0] * a[1]
            })
            .sum();
        // Triangle of the wedge (0.3 × 0.6 / 2) plus the 0.4 × 0.6 body.
        assert!((0.5 * area2 - (0.09 + 0.24)).abs() < 1e-12);
    }

    #[test]
    fn distance_to_the_pylon_is_signed_and_euclidean() {
        let s = mini();
        assert!((distance_to_pylon(&s, [1.5, 0.9]) - 0.5).abs() < 1e-12);
        let h = 0.5f64.sqrt();
        // 0.1 m out from the middle of the upper wedge face.
        let p = [2.15 - 0.1 * h, 1.05 + 0.1 * h];
        assert!((distance_to_pylon(&s, p) - 0.1).abs() < 1e-12);
        // Past the corner (2.3, 1.2) diagonally.
        assert!((distance_to_pylon(&s, [2.3, 1.3]) - 0.1).abs() < 1e-12);
        assert!(distance_to_pylon(&s, [2.5, 0.9]) < 0.0);
    }

    #[test]
    fn tiles_divide_the_footprint_and_cells_stay_below_the_surface() {
        let s = mini();
        let t = tile(&s);
        assert_eq!(t.n, [2, 1]);
        assert!((t.size[0] * t.n[0] as f64 - s.flow.length).abs() < 1e-12);
        assert_eq!(cell_heights(&s), vec![0.25, 0.75, 1.25]);
        let full = super::super::parse::preset("vdls-plug").1;
        assert_eq!(cell_heights(&full), vec![0.5, 1.5, 2.5, 3.5]);
        assert_eq!(tile(&full).n, [5, 4]);
    }

    #[test]
    fn approach_probes_flank_the_pylon_upstream_and_follow_the_wall() {
        let s = mini();
        let corners = pylon_corners(&s);
        let (y_lo, y_hi) = corners.iter().fold((f64::MAX, f64::MIN), |(lo, hi), c| {
            (lo.min(c[1]), hi.max(c[1]))
        });
        for t in [0.0, 0.2] {
            let (x0, x1) = reference_x(&s, t).unwrap();
            let probes = approach_probes(&s, t);
            assert_eq!(probes.len(), 2 * cell_heights(&s).len());
            for (k, p) in probes.iter().enumerate() {
                let z = cell_heights(&s)[k / 2];
                assert_eq!([p.lo[0], p.hi[0]], [x0 as Real, x1 as Real]);
                assert!(f64::from(p.hi[0]) <= s.pylon.x - 0.2 + 1e-6);
                // beside the pylon's width, inside the domain
                let (a, b) = (f64::from(p.lo[1]), f64::from(p.hi[1]));
                assert!(a >= 0.0 && b <= s.flow.width + 1e-6 && (b <= y_lo || a >= y_hi));
                assert!((f64::from(p.lo[2] + p.hi[2]) / 2.0 - z).abs() < 1e-6);
            }
        }
        // walls mode: the region starts 0.2 m behind the moving wall
        let (x_start, _) = reference_x(&s, 0.0).unwrap();
        let (x_later, _) = reference_x(&s, 0.2).unwrap();
        assert!(x_later > x_start);
        // no region once the wall is within 0.2 m + a grain of the pylon's 0.2 m margin
        assert!(approach_probes(&s, 10.0).is_empty());
    }

    #[test]
    fn shear_segments_move_with_the_profile_at_their_mid_height() {
        // vdls-shear's geometry in walls mode (the preset runs recirculating).
        let mut s = super::super::parse::preset("vdls-shear").1;
        s.flow.mode = Mode::Walls;
        let (walls, pylon) = walls(&s, true).unwrap();
        assert_eq!(pylon, walls.len() - 1);
        // Floor, 25 segments upstream (the outflow is open), the pylon.
        assert_eq!(walls.len(), 1 + 25 + 1);
        let u = |k: usize| f64::from(walls[1 + k].velocity[0]);
        assert!((u(0) - 20.0 * 0.05 / 2.5).abs() < 1e-5);
        // The top segment (2.4 m up, open above) at its nominal mid-height too.
        assert!((u(24) - 20.0 * 2.45 / 2.5).abs() < 1e-5);
        let (rest, _) = super::walls(&s, false).unwrap();
        assert!(rest.iter().all(|w| w.velocity == [0.0; 3]));
    }
}
