//! Run parameters: passed to every step, never stored as the source of truth in the world.

use crate::error::Error;
use crate::math::Real;

/// Largest number of walls (planes, plane segments and prisms together).
pub const MAX_WALLS: usize = 64;

/// Largest number of vertices of a prism's cross-section.
pub const MAX_PRISM_VERTICES: usize = 8;

/// The default `dt_safety`: a step may be at most this fraction of the critical step.
/// The stability map (`sionne sweep stability-plug`, `recordings/study/stability-plug`)
/// measures the margin: every run up to 1.0 × the critical step agrees with the smallest
/// step's (largest overlap within 8 %), and the first wrong results that no run-time
/// guard stops are at 1.4 ×: a margin of five.
pub const DEFAULT_DT_SAFETY: f64 = 0.2;

/// Centres closer than this fraction of their radius sum are coincident: the contact
/// normal (the branch vector's direction) is no longer resolved, and under
/// [`OverlapPolicy::Measure`] the step stops with [`crate::Cause::Coincident`]. At 1 % of
/// the radius sum of two 40 mm grains (0.8 mm) a branch vector between coordinates of
/// order 10 m is still about 800 f32 units of the last place long: its direction is known to
/// about 0.1°, so the stop comes before the normal is lost, and long after the grains have
/// gone through each other.
pub const COINCIDENT_FRACTION: Real = 0.01;

/// What the step does with large overlaps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum OverlapPolicy {
    /// Stop when an overlap exceeds [`Params::max_overlap_ratio`] of the smaller radius
    /// ([`crate::Cause::Overlap`]). A wall contact whose centre is on or behind the surface
    /// is evaluated at 10⁻³ R from it (the force stops growing).
    Stop,
    /// Measure large overlaps (the step statistics report the largest) and stop only on
    /// states that are numerically broken: coincident centres
    /// ([`crate::Cause::Coincident`], see [`COINCIDENT_FRACTION`]), a centre that crossed a
    /// wall so that its contact normal flips ([`crate::Cause::ThroughWall`]: more than one
    /// radius behind a full plane, or behind a segment it touched from the front) or, more
    /// than a radius deep, the pylon's medial axis ([`crate::Cause::ThroughPrism`]), and
    /// non-finite states. A centre
    /// on or behind a wall's surface is pushed out along the surface normal (a prism: its
    /// least-deep face) with the true overlap R − d (d < 0 behind).
    Measure,
}

/// The linear spring–dashpot contact with Coulomb friction, in one of two conventions.
///
/// For overlap δ > 0 along the unit normal n (from `j` to `i`), relative velocity
/// v = vᵢ − vⱼ, its normal part vₙ and tangential part v_t (including the surface velocity
/// from spins, v_t ← v_t − ((Rᵢωᵢ + Rⱼωⱼ)/r) × (r n)), effective mass
/// m_c = mᵢmⱼ/(mᵢ+mⱼ) (a fixed particle or wall: m_c = m of the other):
///
/// - normal: Fₙ = (kₙ·δ − cₙ·(v·n))·n;
/// - tangential: the shear displacement s ← s + v_t·dt, kept in the contact plane, gives
///   F_t = −(k_t·s + c_t·v_t), and when |F_t| > μ·|Fₙ| it is scaled onto the Coulomb cone
///   and s set back so that k_t·s + c_t·v_t matches (the LAMMPS rule);
/// - torque on particle k: −R_k · n × F_t.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ContactLaw {
    /// LAMMPS/LIGGGHTS `gran/hooke/history`: stiffnesses in N/m, damping per unit effective
    /// mass (cₙ = m_c·γₙ), tension allowed from the dashpot, shear history projected onto the
    /// new contact plane. Ports peer scripts 1:1.
    Hooke {
        /// Normal stiffness kₙ, N/m.
        kn: Real,
        /// Tangential stiffness k_t, N/m.
        kt: Real,
        /// Normal damping γₙ, 1/s (times the effective mass).
        gamma_n: Real,
        /// Tangential damping γ_t, 1/s (times the effective mass).
        gamma_t: Real,
        /// Friction coefficient μ.
        mu: Real,
    },
    /// PFC-style linear contact: kₙ = E*·A/L with A = π·min(R₁,R₂)², L = R₁+R₂ (a wall:
    /// A = πR², L = R), k_t = kₙ/κ, dashpots c = 2β·√(m_c·k); the normal force never pulls,
    /// and the shear history is rotated (magnitude kept) with the contact plane.
    Linear {
        /// Effective modulus E*, Pa.
        modulus: Real,
        /// Normal-to-shear stiffness ratio κ.
        stiffness_ratio: Real,
        /// Normal critical-damping ratio βₙ.
        damping_normal: Real,
        /// Shear critical-damping ratio β_t.
        damping_shear: Real,
        /// Friction coefficient μ.
        mu: Real,
    },
}

impl ContactLaw {
    /// Friction coefficient.
    pub fn mu(&self) -> Real {
        match *self {
            ContactLaw::Hooke { mu, .. } | ContactLaw::Linear { mu, .. } => mu,
        }
    }

    fn validate(&self) -> Result<(), Error> {
        let bad = |field| Err(Error::InvalidParameter { field });
        match *self {
            ContactLaw::Hooke {
                kn,
                kt,
                gamma_n,
                gamma_t,
                mu,
            } => {
                if !(kn.is_finite() && kn > 0.0) {
                    return bad("contact.kn");
                }
                if !(kt.is_finite() && kt >= 0.0) {
                    return bad("contact.kt");
                }
                if !(gamma_n.is_finite() && gamma_n >= 0.0) {
                    return bad("contact.gamma_n");
                }
                if !(gamma_t.is_finite() && gamma_t >= 0.0) {
                    return bad("contact.gamma_t");
                }
                if !(mu.is_finite() && mu >= 0.0) {
                    return bad("contact.mu");
                }
            }
            ContactLaw::Linear {
                modulus,
                stiffness_ratio,
                damping_normal,
                damping_shear,
                mu,
            } => {
                if !(modulus.is_finite() && modulus > 0.0) {
                    return bad("contact.modulus");
                }
                if !(stiffness_ratio.is_finite() && stiffness_ratio > 0.0) {
                    return bad("contact.stiffness_ratio");
                }
                if !(damping_normal.is_finite() && damping_normal >= 0.0) {
                    return bad("contact.damping_normal");
                }
                if !(damping_shear.is_finite() && damping_shear >= 0.0) {
                    return bad("contact.damping_shear");
                }
                if !(mu.is_finite() && mu >= 0.0) {
                    return bad("contact.mu");
                }
            }
        }
        Ok(())
    }
}

/// The simulation box. Periodic axes wrap; on the others particles must stay inside.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Domain {
    /// Lower corner, m.
    pub lo: [Real; 3],
    /// Upper corner, m.
    pub hi: [Real; 3],
    /// Which axes are periodic.
    pub periodic: [bool; 3],
}

/// The geometry of a wall at time 0.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Shape {
    /// An infinite plane; particles live on the side its normal points to.
    Plane {
        /// A point of the plane at time 0, m.
        point: [Real; 3],
        /// Unit normal pointing into the particles' side.
        normal: [Real; 3],
    },
    /// A horizontal segment of a plane: it acts only on particles whose centre height lies
    /// in `z_range` (`[lo, hi)`) and lies in front of it (a thin plate: a centre behind it
    /// has nothing to touch). A stack of segments with their own velocities imposes a
    /// velocity profile; each particle meets at most one segment of a stack.
    Segment {
        /// A point of the plane at time 0, m.
        point: [Real; 3],
        /// Unit normal pointing into the particles' side.
        normal: [Real; 3],
        /// Heights of the particle centres it acts on, `[lo, hi)`, m.
        z_range: [Real; 2],
    },
    /// A vertical prism (an obstacle standing through the whole height): the convex
    /// polygon `vertices[..count]` in the x–y plane, counter-clockwise, extruded along z.
    /// Particles live outside it.
    Prism {
        /// Cross-section corners at time 0, counter-clockwise, m.
        vertices: [[Real; 2]; MAX_PRISM_VERTICES],
        /// Corners in use (3..=MAX_PRISM_VERTICES).
        count: u8,
    },
}

/// A wall: a shape that may translate. Contacts with it follow the contact law with the
/// wall as a partner of infinite mass and zero radius.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Wall {
    /// Geometry at time 0.
    pub shape: Shape,
    /// Velocity of the wall (translation), m/s; the contact sees it as the surface velocity.
    pub velocity: [Real; 3],
}

impl Wall {
    /// A fixed floor at height `z`, facing up.
    pub const fn floor(z: Real) -> Wall {
        Wall::plane([0.0, 0.0, z], [0.0, 0.0, 1.0])
    }

    /// A fixed infinite plane through `point` (m) with unit `normal` into the particles.
    pub const fn plane(point: [Real; 3], normal: [Real; 3]) -> Wall {
        Wall {
            shape: Shape::Plane { point, normal },
            velocity: [0.0; 3],
        }
    }

    /// A fixed plane segment acting on particle centres with height in `z_range` (m).
    pub const fn segment(point: [Real; 3], normal: [Real; 3], z_range: [Real; 2]) -> Wall {
        Wall {
            shape: Shape::Segment {
                point,
                normal,
                z_range,
            },
            velocity: [0.0; 3],
        }
    }

    /// A fixed vertical prism over the convex counter-clockwise polygon `corners` (m, x–y).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] when there are fewer than 3 or more than
    /// [`MAX_PRISM_VERTICES`] corners, or the polygon is not strictly convex and
    /// counter-clockwise.
    pub fn prism(corners: &[[Real; 2]]) -> Result<Wall, Error> {
        let count = corners.len();
        if !(3..=MAX_PRISM_VERTICES).contains(&count) {
            return Err(Error::InvalidParameter {
                field: "wall.prism corners",
            });
        }
        let mut vertices = [[0.0; 2]; MAX_PRISM_VERTICES];
        vertices[..count].copy_from_slice(corners);
        let wall = Wall {
            shape: Shape::Prism {
                vertices,
                count: count as u8,
            },
            velocity: [0.0; 3],
        };
        wall.validate()?;
        Ok(wall)
    }

    /// The same wall translating with `velocity` (m/s).
    #[must_use]
    pub const fn moving(mut self, velocity: [Real; 3]) -> Wall {
        self.velocity = velocity;
        self
    }

    fn validate(&self) -> Result<(), Error> {
        let bad = |field| Err(Error::InvalidParameter { field });
        if !self.velocity.iter().all(|c| c.is_finite()) {
            return bad("wall.velocity");
        }
        match self.shape {
            Shape::Plane { point, normal } | Shape::Segment { point, normal, .. } => {
                let len2 = normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2];
                if !(len2.is_finite() && crate::math::abs(len2 - 1.0) < 1e-4) {
                    return bad("wall.normal");
                }
                if !point.iter().all(|c| c.is_finite()) {
                    return bad("wall.point");
                }
                if let Shape::Segment { z_range, .. } = self.shape {
                    if z_range[0].is_nan() || z_range[0] >= z_range[1] {
                        return bad("wall.z_range");
                    }
                }
            }
            Shape::Prism { vertices, count } => {
                let n = count as usize;
                if !(3..=MAX_PRISM_VERTICES).contains(&n)
                    || !vertices[..n].iter().flatten().all(|c| c.is_finite())
                {
                    return bad("wall.prism corners");
                }
                // Strictly convex and counter-clockwise: every turn is to the left.
                for k in 0..n {
                    let (a, b, c) = (vertices[k], vertices[(k + 1) % n], vertices[(k + 2) % n]);
                    let cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
                    if cross.is_nan() || cross <= 0.0 {
                        return bad("wall.prism corners (not convex counter-clockwise)");
                    }
                }
            }
        }
        Ok(())
    }
}

/// A velocity profile u(z) along x: the imposed avalanche flow.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Profile {
    /// u(z) = U everywhere (plug flow).
    Plug {
        /// U, m/s.
        velocity: Real,
    },
    /// u(z) = U·z/h for 0 ≤ z ≤ h, 0 below and U above (simple shear over the floor).
    Shear {
        /// U, the velocity at the surface, m/s.
        surface_velocity: Real,
        /// h, the flow height, m.
        height: Real,
    },
}

impl Profile {
    /// u at height `z` (m), m/s.
    #[inline]
    #[must_use]
    pub fn at(&self, z: Real) -> Real {
        match *self {
            Profile::Plug { velocity } => velocity,
            Profile::Shear {
                surface_velocity,
                height,
            } => {
                let s = z / height;
                surface_velocity * s.clamp(0.0, 1.0)
            }
        }
    }

    /// The profile with every velocity multiplied by `k`.
    #[must_use]
    pub fn scaled(&self, k: Real) -> Profile {
        match *self {
            Profile::Plug { velocity } => Profile::Plug {
                velocity: velocity * k,
            },
            Profile::Shear {
                surface_velocity,
                height,
            } => Profile::Shear {
                surface_velocity: surface_velocity * k,
                height,
            },
        }
    }

    /// The largest |u|, m/s.
    #[must_use]
    pub fn max_speed(&self) -> Real {
        match *self {
            Profile::Plug { velocity } => crate::math::abs(velocity),
            Profile::Shear {
                surface_velocity, ..
            } => crate::math::abs(surface_velocity),
        }
    }
}

/// A forcing band (the recirculating flow's drive): particles whose centre lies in
/// `x_range` feel the acceleration ((u(z) − vₓ)/τ, −v_y/τ, 0), which relaxes their
/// horizontal velocity to the profile in about τ; with `vertical` also −v_z/τ (a drag
/// that lets a packing settle at the terminal velocity g·τ).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Forcing {
    /// Streamwise extent of the band, `[lo, hi)`, m.
    pub x_range: [Real; 2],
    /// The velocity profile imposed.
    pub profile: Profile,
    /// Relaxation time τ, s (at least the time step).
    pub relaxation_time: Real,
    /// Whether the vertical velocity is relaxed to zero too.
    pub vertical: bool,
}

/// When a broken bond may form again.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Reform {
    /// After the pair has separated and touched again (default).
    AfterSeparation,
    /// Never: a pair bonds at most once.
    Never,
}

/// The parallel bond (Potyondy & Cundall 2004; PFC's linear parallel bond), in parallel with
/// the contact, modelling sintered snow. Bond radius R̄ = λ̄·min(R₁,R₂), A = πR̄²,
/// I = πR̄⁴/4, J = πR̄⁴/2, k̄ₙ = Ē/L (L = R₁+R₂), k̄ₛ = k̄ₙ/κ̄. Per step, with Δδₙ the increase
/// of overlap, Δuₛ the tangential and Δθ the relative rotation increments:
/// F̄ₙ += k̄ₙAΔδₙ, F̄ₛ −= k̄ₛAΔuₛ, M̄ₜ −= k̄ₛJΔθₜ, M̄_b −= k̄ₙIΔθ_b (all carried with the contact
/// frame). It breaks when σ̄ = −F̄ₙ/A + β̄|M̄_b|R̄/I ≥ σc or
/// τ̄ = |F̄ₛ|/A + β̄|M̄ₜ|R̄/J ≥ c + (F̄ₙ/A)·tan φ̄; a new contact between unbonded particles
/// forms a stress-free bond.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Bond {
    /// Bond modulus Ē, Pa (`None`: the contact's E* for the linear law; for the hooke law
    /// the modulus equivalent to kₙ, Ē = kₙ·L/(π·min(R)²), so that k̄ₙ·A = kₙ at λ̄ = 1).
    pub modulus: Option<Real>,
    /// Normal-to-shear stiffness ratio κ̄ (`None`: the contact's, κ or kₙ/k_t).
    pub stiffness_ratio: Option<Real>,
    /// Bond radius multiplier λ̄ (default 1).
    pub radius_multiplier: Real,
    /// Moment-contribution factor β̄ (default 1).
    pub moment_factor: Real,
    /// Tensile strength σc, Pa.
    pub tensile_strength: Real,
    /// Cohesion c, Pa.
    pub cohesion: Real,
    /// Friction angle φ̄, rad (default 0).
    pub friction_angle: Real,
    /// When broken bonds may form again.
    pub reform: Reform,
    /// Whether particles also bond to the walls they touch (default not). A wall bond
    /// uses A = π(λ̄R)², L = R.
    pub walls: bool,
}

impl Bond {
    /// The bond of a scene with cohesion `sigma_coh` (Pa): σc = c = σ_coh, φ̄ = 0, the
    /// contact's modulus and stiffness ratio, λ̄ = β̄ = 1.
    pub const fn from_cohesion(sigma_coh: Real) -> Bond {
        Bond {
            modulus: None,
            stiffness_ratio: None,
            radius_multiplier: 1.0,
            moment_factor: 1.0,
            tensile_strength: sigma_coh,
            cohesion: sigma_coh,
            friction_angle: 0.0,
            reform: Reform::AfterSeparation,
            walls: false,
        }
    }

    fn validate(&self) -> Result<(), Error> {
        let bad = |field| Err(Error::InvalidParameter { field });
        let positive = |x: Real| x.is_finite() && x > 0.0;
        if self.modulus.is_some_and(|e| !positive(e)) {
            return bad("contact.bond_modulus");
        }
        if self.stiffness_ratio.is_some_and(|k| !positive(k)) {
            return bad("contact.bond_stiffness_ratio");
        }
        if !positive(self.radius_multiplier) {
            return bad("contact.bond_radius_multiplier");
        }
        if !(self.moment_factor.is_finite() && self.moment_factor >= 0.0) {
            return bad("contact.bond_moment_factor");
        }
        if !positive(self.tensile_strength) {
            return bad("contact.bond_tensile_strength");
        }
        if !positive(self.cohesion) {
            return bad("contact.bond_cohesion");
        }
        if !(self.friction_angle >= 0.0 && self.friction_angle < 0.5 * crate::math::PI) {
            return bad("contact.bond_friction_angle");
        }
        Ok(())
    }
}

/// Everything a step needs besides the state.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Params {
    /// Time step, s.
    pub dt: Real,
    /// Gravitational acceleration, m/s².
    pub gravity: [Real; 3],
    /// Contact law (particle–particle and particle–wall).
    pub contact: ContactLaw,
    /// The box.
    pub domain: Domain,
    /// Planar walls (the floor among them).
    pub walls: heapless::Vec<Wall, MAX_WALLS>,
    /// Neighbour-list skin, m: pairs closer than R₁+R₂+skin are listed; the list is rebuilt
    /// when some particle may have moved more than half of it. Default: 0.4 × mean radius.
    pub skin: Real,
    /// `dt` may be at most `dt_safety` × the critical step (default [`DEFAULT_DT_SAFETY`]).
    pub dt_safety: Real,
    /// Stop when an overlap exceeds this fraction of the smaller radius (default 0.5;
    /// with [`OverlapPolicy::Stop`] only).
    pub max_overlap_ratio: Real,
    /// Whether large overlaps stop the step or are measured (see [`OverlapPolicy`]).
    pub overlap: OverlapPolicy,
    /// The parallel bond, or `None` for a cohesionless run (no bond state is touched).
    pub bond: Option<Bond>,
    /// A forcing band relaxing velocities to a profile, or `None`.
    pub forcing: Option<Forcing>,
    /// Time over which the drive — wall velocities and the forcing band's profile —
    /// rises linearly from rest to its full value, s (0: full from the start).
    pub ramp_time: Real,
}

impl Params {
    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |field| Err(Error::InvalidParameter { field });
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("run.dt");
        }
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return bad("run.gravity");
        }
        self.contact.validate()?;
        for a in 0..3 {
            let (lo, hi) = (self.domain.lo[a], self.domain.hi[a]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return bad("domain.lo/hi");
            }
        }
        for wall in &self.walls {
            wall.validate()?;
        }
        if !(self.ramp_time.is_finite() && self.ramp_time >= 0.0) {
            return bad("flow.ramp_time");
        }
        if let Some(f) = &self.forcing {
            let profile_ok = match f.profile {
                Profile::Plug { velocity } => velocity.is_finite(),
                Profile::Shear {
                    surface_velocity,
                    height,
                } => surface_velocity.is_finite() && height.is_finite() && height > 0.0,
            };
            if !profile_ok {
                return bad("flow.velocity/height");
            }
            if f.x_range.iter().any(|x| x.is_nan()) || f.x_range[0] >= f.x_range[1] {
                return bad("flow.forcing x range");
            }
            if !(f.relaxation_time.is_finite() && f.relaxation_time >= self.dt) {
                return bad("flow.forcing_time (must be at least dt)");
            }
        }
        if !(self.skin.is_finite() && self.skin > 0.0) {
            return bad("run.skin");
        }
        if !(self.dt_safety.is_finite() && self.dt_safety > 0.0) {
            return bad("run.dt_safety");
        }
        if !(self.max_overlap_ratio > 0.0 && self.max_overlap_ratio <= 1.0) {
            return bad("run.max_overlap_ratio");
        }
        if let Some(bond) = &self.bond {
            bond.validate()?;
        }
        Ok(())
    }
}

/// The unit tests' parameters: the reference Hooke law (kₙ 6283 N/m, kₜ 2513 N/m, μ 0.5)
/// with dashpots `gamma` (normal, tangential; 1/s), no gravity, no walls, step 1e-4 s.
#[cfg(test)]
pub(crate) fn test_params(domain: Domain, gamma: (Real, Real), skin: Real) -> Params {
    Params {
        dt: 1e-4,
        gravity: [0.0; 3],
        contact: ContactLaw::Hooke {
            kn: 6283.0,
            kt: 2513.0,
            gamma_n: gamma.0,
            gamma_t: gamma.1,
            mu: 0.5,
        },
        domain,
        walls: heapless::Vec::new(),
        skin,
        dt_safety: DEFAULT_DT_SAFETY as Real,
        max_overlap_ratio: 0.5,
        overlap: OverlapPolicy::Stop,
        bond: None,
        forcing: None,
        ramp_time: 0.0,
    }
}
