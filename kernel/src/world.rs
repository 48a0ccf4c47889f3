//! The world: particle state in caller-owned storage, and `step`, which reads as the table
//! of contents of a time step.

use crate::assemble::{
    self, AssembleJob, AssembleStats, CrossJob, CrossWindows, Particles, PreDrift, Shared, Span,
};
use crate::bond::{BondBreak, BondEvents, BondLaw, BreakLog, MAX_BREAKS};
use crate::contact::{Law, PairStats};
use crate::cut::{Bounds, Cut};
use crate::error::{Cause, Error};
use crate::exec::{even_bounds, split_at_bounds, Executor, Phase, MAX_CHUNKS};
use crate::integrate::{self, DriftJob};
use crate::math::{self, Real, Vec3};
use crate::neighbor::{self, Lists, Moved, Tables};
use crate::params::{Domain, Forcing, OverlapPolicy, Params, MAX_WALLS};
use crate::stability;
use crate::storage::{
    Aux, Body, BondSlot, Capacity, Column, HistorySlot, Listed, Load, Moment, PairOut, PairSlot,
    Storage, WallSlot,
};
use crate::wall;

/// A sphere to add to the world.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Sphere {
    /// Centre, m.
    pub position: [Real; 3],
    /// Velocity, m/s.
    pub velocity: [Real; 3],
    /// Angular velocity, rad/s.
    pub omega: [Real; 3],
    /// Radius, m.
    pub radius: Real,
    /// Density, kg/m³ (mass = density·4/3·π·R³, inertia = 2/5·m·R²).
    pub density: Real,
    /// A fixed particle takes part in contacts but never moves.
    pub fixed: bool,
}

impl Sphere {
    /// A sphere at rest.
    pub const fn at_rest(position: [Real; 3], radius: Real, density: Real) -> Sphere {
        Sphere {
            position,
            velocity: [0.0; 3],
            omega: [0.0; 3],
            radius,
            density,
            fixed: false,
        }
    }
}

/// What a step (or the priming force evaluation) saw.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct StepStats {
    /// Touching particle pairs.
    pub contacts: u32,
    /// Touching particle–wall pairs.
    pub wall_contacts: u32,
    /// Largest overlap over the smaller radius, of any contact.
    pub max_overlap_ratio: Real,
    /// Whether the neighbour lists were rebuilt this step.
    pub rebuilt: bool,
    /// Live parallel bonds after the step.
    pub bonds: u32,
    /// Bonds that broke this step.
    pub bonds_broken: u32,
    /// Bonds that formed this step.
    pub bonds_formed: u32,
    /// Particle centres inside a prism (the pylon) — deep penetrations held by the prism
    /// contact under [`crate::OverlapPolicy::Measure`].
    pub centres_inside_prisms: u32,
}

/// The parameters the last validation was done for (re-validated when they change).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Checked {
    contact: crate::params::ContactLaw,
    bond: Option<crate::params::Bond>,
    dt: Real,
    dt_safety: Real,
    has_walls: bool,
    generation: u64,
}

/// The parameters the neighbour lists were built for.
#[derive(Clone, Debug, PartialEq)]
struct ListKey {
    domain: Domain,
    bond: Option<crate::params::Bond>,
    skin: Real,
    walls: heapless::Vec<crate::params::Wall, MAX_WALLS>,
    dt: Real,
    generation: u64,
}

/// The DEM world. See the crate docs for the step and the determinism contract.
pub struct World<'a> {
    bodies: &'a mut [Body],
    aux: &'a mut [Aux],
    listed: &'a mut [Listed],
    moments: &'a mut [Moment],
    loads: &'a mut [Load],
    pairs: &'a mut [PairSlot],
    bonds: &'a mut [BondSlot],
    history: &'a mut [HistorySlot],
    history_bonds: &'a mut [BondSlot],
    pair_out: &'a mut [PairOut],
    pairs_by_j: &'a mut [u32],
    columns: &'a mut [Column],
    walls: &'a mut [WallSlot],
    cells: &'a mut [u32],
    sorted: &'a mut [u32],
    index: &'a mut [u32],
    s: State,
}

/// Everything of a world besides its storage's slices: what [`World::park`] keeps while
/// the storage is handed back to its owner.
#[derive(Clone, Debug)]
struct State {
    len: usize,
    step: u64,
    time: f64,
    generation: u64,
    lists: Lists,
    /// Completed or attempted list builds (a rebuild renumbers the tables).
    list_builds: u64,
    spans: SpanCache,
    /// The assembly's cut into ranges, kept for a list build.
    cut: Cut,
    list_key: Option<ListKey>,
    built_time: f64,
    primed: bool,
    checked: Option<Checked>,
    dt_crit: f64,
    /// The particles' displacements since the list build and in the next drift, as of
    /// the last evaluation.
    moved: Moved,
    worst_overlap: u32,
    /// A numerically broken state the last evaluation found: (storage index, cause).
    broken: Option<(u32, Cause)>,
    last: StepStats,
    breaks: heapless::Vec<BondBreak, MAX_BREAKS>,
    breaks_dropped: u32,
    bonds_broken: u64,
    bonds_formed: u64,
    /// The list build, thread count, output capacity and whether the transpose index was
    /// built that the number of ranges was found for, and that number.
    fit: Option<((u64, usize, usize, bool), usize)>,
    /// Outputs the cross pairs of a cut into the executor's ranges need.
    cross_wanted: usize,
}

/// A world without its storage ([`World::park`]): resumed in the same storage, or in that
/// storage grown ([`World::park_to_grow`]), it steps on with the same bits.
#[derive(Clone, Debug)]
pub struct Parked {
    capacity: Capacity,
    state: State,
}

impl Parked {
    /// The capacities of the storage it must be resumed in.
    pub fn capacity(&self) -> Capacity {
        self.capacity
    }

    /// Resume in storage of `capacity` instead: the storage parked by
    /// [`World::park_to_grow`], its slices lengthened (or shortened) with their fronts
    /// kept. A transpose index added here ([`Capacity::transpose_index`]) is built at
    /// the next list build; until then the world steps on one range, with the same bits.
    /// Fails with [`Error::StorageMismatch`], changing nothing, when the world was not
    /// parked to grow or `capacity` cannot hold what it holds.
    pub fn grow(&mut self, capacity: Capacity) -> Result<(), Error> {
        let lists = self.state.lists;
        let short = [
            (
                "walls (parked to grow)",
                usize::from(lists.wall_half == 0),
                1,
            ),
            ("bodies", capacity.particles, self.capacity.particles),
            ("pairs", capacity.pairs, lists.pair_count),
            ("walls", capacity.wall_contacts, lists.wall_count),
            (
                "bonds",
                usize::from(capacity.bonds),
                usize::from(self.capacity.bonds),
            ),
            (
                "loads",
                usize::from(capacity.loads),
                usize::from(self.capacity.loads),
            ),
        ]
        .into_iter()
        .find(|&(_, len, required)| len < required);
        if let Some((what, len, required)) = short {
            return Err(Error::StorageMismatch {
                what,
                len,
                required,
            });
        }
        if !capacity.transpose_index {
            self.state.lists.indexed = false;
        }
        self.capacity = capacity;
        Ok(())
    }
}

impl<'a> World<'a> {
    /// An empty world in the given storage (its lengths set the capacities, see
    /// [`Storage`]).
    pub fn new(storage: Storage<'a>) -> Result<World<'a>, Error> {
        let n = storage.bodies.len();
        let p = storage.pairs.len();
        let check = |what, len: usize, required: usize| {
            if len < required {
                Err(Error::StorageMismatch {
                    what,
                    len,
                    required,
                })
            } else {
                Ok(())
            }
        };
        check("aux", storage.aux.len(), n)?;
        check("listed", storage.listed.len(), n)?;
        if !storage.loads.is_empty() {
            check("loads", storage.loads.len(), n)?;
        }
        check("sorted", storage.sorted.len(), n)?;
        check("index", storage.index.len(), n)?;
        if !storage.pairs_by_j.is_empty() {
            check("pairs_by_j", storage.pairs_by_j.len(), p)?;
            check("columns", storage.columns.len(), n)?;
        }
        if !storage.bonds.is_empty() {
            check("bonds", storage.bonds.len(), p)?;
            check("moments", storage.moments.len(), n)?;
            check(
                "history_bonds",
                storage.history_bonds.len(),
                storage.history.len(),
            )?;
        }
        check("cells", storage.cells.len(), 2)?;
        if n > crate::storage::MAX_PARTICLES {
            return Err(Error::PoolTooLarge {
                capacity: n,
                limit: crate::storage::MAX_PARTICLES,
            });
        }
        if p > u32::MAX as usize / 2 {
            return Err(Error::StorageMismatch {
                what: "pairs",
                len: p,
                required: u32::MAX as usize / 2,
            });
        }
        Ok(World {
            bodies: storage.bodies,
            aux: storage.aux,
            listed: storage.listed,
            moments: storage.moments,
            loads: storage.loads,
            pairs: storage.pairs,
            bonds: storage.bonds,
            history: storage.history,
            history_bonds: storage.history_bonds,
            pair_out: storage.pair_out,
            pairs_by_j: storage.pairs_by_j,
            columns: storage.columns,
            walls: storage.walls,
            cells: storage.cells,
            sorted: storage.sorted,
            index: storage.index,
            s: State {
                len: 0,
                step: 0,
                time: 0.0,
                generation: 0,
                lists: Lists::default(),
                list_builds: 0,
                spans: SpanCache::default(),
                cut: Cut::default(),
                list_key: None,
                built_time: 0.0,
                primed: false,
                checked: None,
                dt_crit: f64::INFINITY,
                moved: Moved::default(),
                worst_overlap: 0,
                broken: None,
                last: StepStats::default(),
                breaks: heapless::Vec::new(),
                breaks_dropped: 0,
                bonds_broken: 0,
                bonds_formed: 0,
                fit: None,
                cross_wanted: 0,
            },
        })
    }

    /// Set this world aside and hand its storage back: [`World::resume`] in the same
    /// storage (untouched meanwhile) continues it where it stopped, with the same bits.
    pub fn park(self) -> Parked {
        Parked {
            capacity: self.capacity(),
            state: self.s,
        }
    }

    /// Continue a [`World::park`]ed world in `storage`: its own storage again, grown or
    /// not (see [`World::park_to_grow`]). The storage's capacities must be the parked
    /// ones ([`Error::StorageMismatch`] names the first that differs).
    pub fn resume(storage: Storage<'a>, parked: &Parked) -> Result<World<'a>, Error> {
        let mut world = World::new(storage)?;
        let (have, want) = (world.capacity(), parked.capacity);
        let differs = [
            ("bodies", have.particles, want.particles),
            ("pairs", have.pairs, want.pairs),
            ("history", have.histories, want.histories),
            ("pair_out", have.cross_pairs, want.cross_pairs),
            ("walls", 2 * have.wall_contacts, 2 * want.wall_contacts),
            ("cells", have.cells + 1, want.cells + 1),
            ("bonds", usize::from(have.bonds), usize::from(want.bonds)),
            ("loads", usize::from(have.loads), usize::from(want.loads)),
            (
                "pairs_by_j",
                usize::from(have.transpose_index),
                usize::from(want.transpose_index),
            ),
        ]
        .into_iter()
        .find(|&(_, len, required)| len != required);
        if let Some((what, len, required)) = differs {
            return Err(Error::StorageMismatch {
                what,
                len,
                required,
            });
        }
        world.s = parked.state.clone();
        Ok(world)
    }

    /// Set this world aside to grow its storage: like [`World::park`], after moving the
    /// active pair, bond and wall tables to the front of their slices (each table is two
    /// halves, the active one and the rebuild's target). The owner may then lengthen the
    /// slices, keeping what is at their front (`Vec::resize`), and [`Parked::grow`] to
    /// the new capacities before [`World::resume`]. Used after [`Error::PairTableFull`],
    /// [`Error::WallTableFull`] or [`Error::GridFull`], which leave the world as it was
    /// before the list build that found the tables too small; the grown world steps on
    /// with the bits it would have had with that storage from the start.
    pub fn park_to_grow(mut self) -> Parked {
        let lists = &mut self.s.lists;
        let half = self.walls.len() / 2;
        let (at, count) = (lists.wall_half * half, lists.wall_count);
        self.walls.copy_within(at..at + count, 0);
        lists.wall_half = 0;
        self.park()
    }

    /// Outputs the pairs that cross from one range of the parallel assembly to the next
    /// needed at the last list build, for the executor's number of ranges: a
    /// [`Capacity::cross_pairs`] below it steps on fewer ranges (the same bits, less in
    /// parallel). 0 on one thread.
    pub fn cross_pairs_wanted(&self) -> usize {
        self.s.cross_wanted
    }

    /// The capacities of this world's storage.
    pub fn capacity(&self) -> Capacity {
        Capacity {
            particles: self.bodies.len(),
            pairs: self.pairs.len(),
            histories: self.history.len(),
            cross_pairs: self.pair_out.len(),
            wall_contacts: self.walls.len() / 2,
            cells: self.cells.len().saturating_sub(1),
            bonds: !self.bonds.is_empty(),
            loads: !self.loads.is_empty(),
            transpose_index: !self.pairs_by_j.is_empty(),
        }
    }

    /// Add a sphere; returns its stable id. Fails, changing nothing, when the pool is full or
    /// the sphere is invalid.
    pub fn spawn(&mut self, s: Sphere) -> Result<u32, Error> {
        let particle = self.s.len;
        if particle >= self.bodies.len() {
            return Err(Error::PoolFull {
                capacity: self.bodies.len(),
            });
        }
        let finite3 = |a: [Real; 3]| a.iter().all(|c| c.is_finite());
        let invalid = |field| Err(Error::InvalidParticle { particle, field });
        if !(s.radius.is_finite() && s.radius > 0.0) {
            return invalid("radius");
        }
        if !(s.density.is_finite() && s.density > 0.0) {
            return invalid("density");
        }
        if !finite3(s.position) {
            return invalid("position");
        }
        if !(finite3(s.velocity) && finite3(s.omega)) {
            return invalid("velocity");
        }
        let r = s.radius;
        let mass = s.density * (4.0 / 3.0) * math::PI * r * r * r;
        let inertia = 0.4 * mass * r * r;
        if !(mass.is_finite() && mass > 0.0 && inertia > 0.0) {
            return invalid("density");
        }
        let (inv_mass, inv_inertia) = if s.fixed {
            (0.0, 0.0)
        } else {
            (1.0 / mass, 1.0 / inertia)
        };
        self.bodies[particle] = Body {
            x: math::vec3(s.position),
            v: if s.fixed {
                Vec3::ZERO
            } else {
                math::vec3(s.velocity)
            },
            w: if s.fixed {
                Vec3::ZERO
            } else {
                math::vec3(s.omega)
            },
            radius: r,
            mass,
            inv_mass,
            inv_inertia,
        };
        self.aux[particle] = Aux {
            id: particle as u32,
            ..Aux::ZERO
        };
        self.listed[particle] = Listed::ZERO;
        if let Some(load) = self.loads.get_mut(particle) {
            *load = Load::ZERO;
        }
        self.index[particle] = particle as u32;
        self.s.len += 1;
        self.s.generation += 1;
        self.s.primed = false;
        Ok(particle as u32)
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.s.len
    }

    /// Whether the world has no particles.
    pub fn is_empty(&self) -> bool {
        self.s.len == 0
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.s.step
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.s.time
    }

    /// Bonds broken and formed since the world was created.
    pub fn bond_totals(&self) -> (u64, u64) {
        (self.s.bonds_broken, self.s.bonds_formed)
    }

    /// Where bonds broke in the last step, in pair-table order — the same for any thread
    /// count (at most [`MAX_BREAKS`]; see [`World::bond_breaks_dropped`]).
    pub fn bond_breaks(&self) -> &[BondBreak] {
        &self.s.breaks
    }

    /// Breakages of the last step beyond those kept by [`World::bond_breaks`].
    pub fn bond_breaks_dropped(&self) -> u32 {
        self.s.breaks_dropped
    }

    /// Entries of the active tables: particle pairs in reach and particle–wall pairs in
    /// reach (what the capacities must hold at this state).
    pub fn listed(&self) -> (usize, usize) {
        (self.s.lists.pair_count, self.s.lists.wall_count)
    }

    /// Statistics of the last step.
    pub fn last_stats(&self) -> StepStats {
        self.s.last
    }

    /// Position of particle `id`, m (`None` past the end).
    pub fn position(&self, id: usize) -> Option<[Real; 3]> {
        self.body(id).map(|b| math::array(b.x))
    }

    /// Velocity of particle `id`, m/s.
    pub fn velocity(&self, id: usize) -> Option<[Real; 3]> {
        self.body(id).map(|b| math::array(b.v))
    }

    /// Angular velocity of particle `id`, rad/s.
    pub fn omega(&self, id: usize) -> Option<[Real; 3]> {
        self.body(id).map(|b| math::array(b.w))
    }

    /// Radius of particle `id`, m.
    pub fn radius(&self, id: usize) -> Option<Real> {
        self.body(id).map(|b| b.radius)
    }

    /// Mass of particle `id`, kg.
    pub fn mass(&self, id: usize) -> Option<Real> {
        self.body(id).map(|b| b.mass)
    }

    /// Contact force on particle `id` at the end of the last step (gravity excluded), N.
    pub fn force(&self, id: usize) -> Option<[Real; 3]> {
        self.slot(id).map(|k| math::array(self.aux[k].force))
    }

    /// Torque on particle `id` at the end of the last step, N·m.
    pub fn torque(&self, id: usize) -> Option<[Real; 3]> {
        self.slot(id).map(|k| math::array(self.aux[k].torque))
    }

    /// Set the velocity of a movable particle, m/s (ignored for fixed or unknown ones).
    pub fn set_velocity(&mut self, id: usize, v: [Real; 3]) {
        if let Some(k) = self.slot(id) {
            if self.bodies[k].inv_mass != 0.0 {
                self.bodies[k].v = math::vec3(v);
                self.s.primed = false;
            }
        }
    }

    /// Set the angular velocity of a movable particle, rad/s.
    pub fn set_omega(&mut self, id: usize, w: [Real; 3]) {
        if let Some(k) = self.slot(id) {
            if self.bodies[k].inv_mass != 0.0 {
                self.bodies[k].w = math::vec3(w);
                self.s.primed = false;
            }
        }
    }

    /// Apply a constant external force to particle `id` from the next step on, N (it is
    /// part of the force the particle reports). An unknown `id` changes nothing.
    ///
    /// # Errors
    ///
    /// [`Error::StorageMismatch`] when the storage holds no loads ([`Capacity::loads`]).
    pub fn set_load(&mut self, id: usize, force: [Real; 3]) -> Result<(), Error> {
        if self.loads.is_empty() {
            return Err(Error::StorageMismatch {
                what: "loads",
                len: 0,
                required: self.bodies.len(),
            });
        }
        if let Some(k) = self.slot(id) {
            self.loads[k].force = math::vec3(force);
        }
        Ok(())
    }

    /// Storage slot of particle `id`.
    #[inline]
    pub(crate) fn slot(&self, id: usize) -> Option<usize> {
        (id < self.s.len).then(|| self.index[id] as usize)
    }

    fn body(&self, id: usize) -> Option<&Body> {
        self.slot(id).map(|k| &self.bodies[k])
    }

    /// Particle records in id order.
    pub(crate) fn bodies_by_id(&self) -> impl Iterator<Item = &Body> + '_ {
        self.index[..self.s.len]
            .iter()
            .map(|&k| &self.bodies[k as usize])
    }

    pub(crate) fn live_bodies(&self) -> &[Body] {
        &self.bodies[..self.s.len]
    }

    pub(crate) fn live_aux(&self) -> &[Aux] {
        &self.aux[..self.s.len]
    }

    /// The live particles, the active pair table, and the list build's per-particle
    /// scratch (free between list builds) for a diagnostic that counts per particle.
    pub(crate) fn pairs_and_scratch(
        &mut self,
    ) -> (
        &[Body],
        impl Iterator<Item = (usize, &PairSlot)> + '_,
        &mut [u32],
    ) {
        let n = self.s.len;
        let pairs = &self.pairs[..self.s.lists.pair_count];
        let rows = neighbor::pairs_with_rows(pairs, &self.aux[..n]);
        (&self.bodies[..n], rows, &mut self.sorted[..n])
    }

    /// The active pair table (its rows are the live particles' `Aux::pairs`).
    pub(crate) fn active_pair_slots(&self) -> &[PairSlot] {
        &self.pairs[..self.s.lists.pair_count]
    }

    /// The active pair table, in order, each pair with the first particle `i` of its row.
    pub(crate) fn active_pairs(&self) -> impl Iterator<Item = (usize, &PairSlot)> + '_ {
        neighbor::pairs_with_rows(self.active_pair_slots(), self.live_aux())
    }

    /// The bond states beside the active pair table (empty without bond storage).
    pub(crate) fn active_bonds(&self) -> &[BondSlot] {
        if self.bonds.is_empty() {
            return &[];
        }
        &self.bonds[..self.s.lists.pair_count]
    }

    /// The active wall-contact table.
    pub(crate) fn active_walls(&self) -> &[WallSlot] {
        let base = self.s.lists.wall_half * (self.walls.len() / 2);
        &self.walls[base..base + self.s.lists.wall_count]
    }

    /// The critical time step for these parameters and the current particles, s.
    pub fn critical_step(&self, params: &Params) -> f64 {
        let bond = params.bond.map(|b| BondLaw::new(b, &params.contact));
        stability::critical_step(
            self.live_bodies(),
            &params.contact,
            bond.as_ref(),
            !params.walls.is_empty(),
        )
    }

    /// Validate `params` (cached until they or the particles change) and refuse a `dt`
    /// above `dt_safety · dt_crit`.
    fn check(&mut self, params: &Params) -> Result<(), Error> {
        let key = Checked {
            contact: params.contact,
            bond: params.bond,
            dt: params.dt,
            dt_safety: params.dt_safety,
            has_walls: !params.walls.is_empty(),
            generation: self.s.generation,
        };
        if self.s.checked == Some(key) {
            return Ok(());
        }
        params.validate()?;
        if params.bond.is_some() && self.bonds.len() < self.pairs.len() {
            return Err(Error::StorageMismatch {
                what: "bonds (the run has cohesion)",
                len: self.bonds.len(),
                required: self.pairs.len(),
            });
        }
        self.s.dt_crit = self.critical_step(params);
        let max_dt = f64::from(params.dt_safety) * self.s.dt_crit;
        // A step set to the bound itself passes: `dt` and `dt_safety` are stored in `Real`,
        // whose rounding can put their ratio one unit above it.
        if f64::from(params.dt) > max_dt * (1.0 + 2.0 * f64::from(Real::EPSILON)) {
            return Err(Error::TimeStepTooLarge {
                dt: f64::from(params.dt),
                max_dt,
                dt_crit: self.s.dt_crit,
            });
        }
        self.s.checked = Some(key);
        Ok(())
    }

    /// Evaluate the loads at the current state without moving anything (done by the first
    /// step anyway; call it to read forces or contacts before stepping).
    pub fn prime<E: Executor>(&mut self, params: &Params, exec: &E) -> Result<StepStats, Error> {
        self.check(params)?;
        self.refresh_lists(params, exec, true)?;
        let mut stats = self.evaluate(params, exec, false, false)?;
        stats.rebuilt = true;
        self.s.primed = true;
        self.s.last = stats;
        Ok(stats)
    }

    /// Phase API (benches, diagnostics): rebuild the neighbour lists now.
    pub fn rebuild_neighbours<E: Executor>(
        &mut self,
        params: &Params,
        exec: &E,
    ) -> Result<(), Error> {
        self.check(params)?;
        self.refresh_lists(params, exec, true).map(|_| ())
    }

    /// Phase API: the contact forces and the gather at the current state, without moving
    /// anything or advancing the shear histories (the lists must be current).
    pub fn compute_forces<E: Executor>(
        &mut self,
        params: &Params,
        exec: &E,
    ) -> Result<StepStats, Error> {
        self.check(params)?;
        if self.s.list_key.is_none() {
            self.refresh_lists(params, exec, true)?;
        }
        self.evaluate(params, exec, false, false)
    }

    /// Phase API: the kick-drift alone (no forces, no time advance).
    pub fn kick_drift<E: Executor>(&mut self, params: &Params, exec: &E) {
        self.run_drift(exec, math::vec3(params.gravity), params.dt);
    }

    /// Advance one step of `params.dt`:
    ///
    /// 1. validate the parameters (once) and, on the first step, evaluate the initial loads;
    /// 2. rebuild the neighbour lists if a particle or wall may have used up the skin;
    /// 3. kick-drift;
    /// 4. contact forces of every listed pair;
    /// 5. gather per particle, wall contacts, closing kick;
    /// 6. the guards: non-finite state; an overlap beyond `max_overlap_ratio`
    ///    ([`OverlapPolicy::Stop`]) or a numerically broken state
    ///    ([`OverlapPolicy::Measure`]).
    pub fn step<E: Executor>(&mut self, params: &Params, exec: &E) -> Result<StepStats, Error> {
        self.check(params)?;
        if !self.s.primed {
            self.prime(params, exec)?;
        }
        let rebuilt = self.refresh_lists(params, exec, false)?;

        // The kick-drift is taken inside the evaluation (see `Shared::fused_drift`).
        self.s.time += f64::from(params.dt);
        let mut stats = self.evaluate(params, exec, true, true)?;
        self.s.step += 1;
        stats.rebuilt = rebuilt;
        self.s.last = stats;
        self.guard(params, &stats)?;
        Ok(stats)
    }

    /// The overlap guard after a step. [`OverlapPolicy::Stop`]: an overlap beyond
    /// `max_overlap_ratio` of the smaller radius. [`OverlapPolicy::Measure`]: only a
    /// numerically broken state — coincident centres, a crossed wall or prism (see
    /// [`crate::wall`]'s contact); large overlaps are measured (`max_overlap_ratio` of the
    /// stats).
    fn guard(&self, params: &Params, stats: &StepStats) -> Result<(), Error> {
        let (particle, cause) = match params.overlap {
            OverlapPolicy::Stop if stats.max_overlap_ratio > params.max_overlap_ratio => {
                (self.s.worst_overlap, Cause::Overlap)
            }
            OverlapPolicy::Measure => match self.s.broken {
                Some(found) => found,
                None => return Ok(()),
            },
            OverlapPolicy::Stop => return Ok(()),
        };
        Err(Error::Unstable {
            step: self.s.step,
            particle: self.aux[particle as usize].id,
            cause,
        })
    }
}

impl World<'_> {
    /// Rebuild the neighbour lists when they are missing, were built for other parameters,
    /// or the next drift may carry a particle (or wall) past the skin. Returns whether it
    /// rebuilt. Refuses a step whose single drift would use up half the skin.
    fn refresh_lists<E: Executor>(
        &mut self,
        params: &Params,
        exec: &E,
        force: bool,
    ) -> Result<bool, Error> {
        let key = ListKey {
            domain: params.domain,
            bond: params.bond,
            skin: params.skin,
            walls: params.walls.clone(),
            dt: params.dt,
            generation: self.s.generation,
        };
        let skin = params.skin;
        let wall_speed = params
            .walls
            .iter()
            .map(|w| math::length(math::vec3(w.velocity)))
            .fold(0.0, |a: Real, b| if b > a { b } else { a });
        let valid = self.s.list_key.as_ref() == Some(&key);
        let t_new = self.s.time + f64::from(params.dt);
        // Whether, after the next drift, a pair may have closed by the skin, or a particle
        // come closer by the skin to a wall (which has moved since the build).
        let moved = self.s.moved;
        let (travel_new, _) = wall::ramp_motion(t_new, params.ramp_time);
        let (travel_built, _) = wall::ramp_motion(self.s.built_time, params.ramp_time);
        let walls_reached = params.walls.iter().any(|w| {
            let shift = math::vec3(w.velocity) * (travel_new - travel_built);
            moved.wall_bound(shift) >= skin
        });
        let needed = force || !valid || moved.pair_bound() >= skin || walls_reached;
        if !needed {
            return Ok(false);
        }
        if valid
            && (2.0 * moved.next_step() >= skin
                || moved.next_step() + wall_speed * params.dt >= skin)
        {
            return Err(Error::Unstable {
                step: self.s.step,
                particle: self.fastest_particle(params),
                cause: Cause::TooFast,
            });
        }
        let walls_now = wall::walls_at(params, self.s.time);
        let bond_reach = self.bond_reach(params);
        self.s.list_builds += 1;
        neighbor::rebuild(
            exec,
            Tables {
                bodies: self.bodies,
                aux: self.aux,
                listed: self.listed,
                loads: self.loads,
                pairs: self.pairs,
                bonds: self.bonds,
                history: self.history,
                history_bonds: self.history_bonds,
                pairs_by_j: self.pairs_by_j,
                columns: self.columns,
                walls: self.walls,
                cells: self.cells,
                sorted: self.sorted,
                index: self.index,
            },
            &mut self.s.lists,
            self.s.len,
            &params.domain,
            &walls_now,
            skin,
            bond_reach,
            self.s.step,
        )?;
        self.s.list_key = Some(key);
        self.s.built_time = self.s.time;
        self.s.moved = self.s.moved.at_build();
        Ok(true)
    }

    /// Stable id of the particle whose next drift is longest (for the error message).
    fn fastest_particle(&self, params: &Params) -> u32 {
        let g = math::vec3(params.gravity);
        let mut best = (0.0, 0u32);
        for (b, a) in self.live_bodies().iter().zip(self.live_aux()) {
            let v = math::length(b.v + (a.force * b.inv_mass + g) * (0.5 * params.dt));
            if v > best.0 {
                best = (v, a.id);
            }
        }
        best.1
    }

    fn run_drift<E: Executor>(&mut self, exec: &E, gravity: Vec3, dt: Real) {
        let n = self.s.len;
        let bounds = even_bounds(n, exec.chunks());
        let bodies = split_at_bounds(&mut self.bodies[..n], &bounds);
        let aux = split_at_bounds(&mut self.aux[..n], &bounds);
        let mut jobs: heapless::Vec<DriftJob<'_>, MAX_CHUNKS> = bodies
            .into_iter()
            .zip(aux)
            .map(|(bodies, aux)| DriftJob { bodies, aux })
            .collect();
        exec.run(Phase::Drift, &mut jobs, &|job| {
            integrate::kick_drift(job, gravity, dt);
        });
    }

    /// Loads at the current positions (see [`crate::assemble`]), with the closing kick
    /// when `kick`; without it, and without advancing the shear histories, when priming.
    /// With `fused_drift` it first takes the step's kick-drift (see [`Shared::fused_drift`]).
    fn evaluate<E: Executor>(
        &mut self,
        params: &Params,
        exec: &E,
        kick: bool,
        fused_drift: bool,
    ) -> Result<StepStats, Error> {
        let law = Law::new(params.contact);
        let images = neighbor::image_shifts(&params.domain);
        let walls_now = wall::walls_at(params, self.s.time);
        let shared = Shared {
            images: &images,
            walls_now: &walls_now,
            law: &law,
            gravity: math::vec3(params.gravity),
            dt: params.dt,
            history_dt: if kick { params.dt } else { 0.0 },
            kick,
            fused_drift,
            bond: params.bond.map(|b| BondLaw::new(b, &params.contact)),
            forcing: params.forcing.map(|f| Forcing {
                profile: f
                    .profile
                    .scaled(crate::wall::ramp_motion(self.s.time, params.ramp_time).1),
                ..f
            }),
            overlap: params.overlap,
        };
        let with_bonds = shared.bond.is_some();
        let n = self.s.len;
        let pair_count = self.s.lists.pair_count;
        let wall_count = self.s.lists.wall_count;
        let wall_base = self.s.lists.wall_half * (self.walls.len() / 2);

        // Ranges of particles with about equal numbers of pair rows (the work is in the
        // pairs, and they are denser at the bottom of a bed), as many as the cross pairs'
        // outputs have room for, and the rows and wall slots they own.
        let (bounds, row_bounds, windows) = self.fitting_cut(exec.chunks());
        let wall_bounds = first_slots(&bounds, &self.aux[..n], wall_count, |a| a.walls.0);
        let ranges = bounds.len() - 1;
        let mut pair_stats = PairStats::default();
        let mut bond_events = BondEvents::default();

        // The fused drift, part 1: the particles cross pairs read move first.
        if fused_drift {
            self.drift_spans(exec, &bounds, &shared);
        }

        // The bonds each range's cross pairs broke (empty logs with a single range).
        let mut cross_breaks: heapless::Vec<BreakLog, MAX_CHUNKS> =
            (0..ranges).map(|_| BreakLog::default()).collect();

        // Touching pairs and live bonds of each range's cross pairs (for the next cut).
        let mut cross_touches = [0u32; MAX_CHUNKS];
        // What each range was busy with this step, ns, if the executor times its chunks.
        let mut busy = [0u64; MAX_CHUNKS];
        let mut cross_busy = [0u64; MAX_CHUNKS];
        let mut cross_timed = true;

        // 1. Cross pairs (none with a single range).
        if ranges > 1 {
            let slots = split_at_bounds(&mut self.pairs[..pair_count], &row_bounds);
            let window_bounds: heapless::Vec<usize, { MAX_CHUNKS + 1 }> = (0..ranges)
                .map(|t| windows.window(t).start)
                .chain([windows.total])
                .collect();
            let outs = split_at_bounds(&mut self.pair_out[..windows.total], &window_bounds);
            let bonds = chunks_if(self.bonds, with_bonds, &row_bounds);
            let mut jobs: heapless::Vec<CrossJob<'_>, MAX_CHUNKS> = slots
                .into_iter()
                .zip(outs)
                .zip(bonds)
                .enumerate()
                .map(|(t, ((slots, out), bonds))| CrossJob {
                    tail: self.s.spans.spans[t].tail,
                    end: bounds[t + 1] as u32,
                    pair_base: row_bounds[t] as u32,
                    first: windows.first(t) - row_bounds[t],
                    breaks: BreakLog::default(),
                    slots,
                    bonds,
                    out,
                    stats: PairStats::default(),
                    events: BondEvents::default(),
                })
                .collect();
            let (bodies, aux): (&[Body], &[Aux]) = (&self.bodies[..n], &self.aux[..n]);
            exec.run(Phase::CrossPairs, &mut jobs, &|job| {
                assemble::cross_pairs(job, bodies, aux, &shared);
            });
            cross_timed = exec.busy_ns(Phase::CrossPairs, &mut cross_busy[..jobs.len()]);
            for ((job, log), t) in jobs
                .iter()
                .zip(cross_breaks.iter_mut())
                .zip(cross_touches.iter_mut())
            {
                *t = job.stats.contacts + job.events.bonds;
                pair_stats.merge(&job.stats);
                bond_events.merge(&job.events);
                *log = job.breaks.clone();
            }
        }

        // 2. Rows, walls, closing kick (and the rest of the fused drift).
        let spans = self.s.spans.spans.clone();
        let bodies = split_at_bounds(&mut self.bodies[..n], &bounds);
        let aux = split_at_bounds(&mut self.aux[..n], &bounds);
        let listed = split_at_bounds(&mut self.listed[..n], &bounds);
        let indexed = self.s.lists.indexed;
        let columns = chunks_if(self.columns, indexed, &bounds);
        let moments = chunks_if(self.moments, with_bonds, &bounds);
        let loads = chunks_if(self.loads, !self.loads.is_empty(), &bounds);
        let slots = split_at_bounds(&mut self.pairs[..pair_count], &row_bounds);
        let walls = split_at_bounds(
            &mut self.walls[wall_base..wall_base + wall_count],
            &wall_bounds,
        );
        let bonds = chunks_if(self.bonds, with_bonds, &row_bounds);
        let particles = bodies
            .into_iter()
            .zip(aux)
            .zip(listed)
            .zip(columns)
            .zip(moments)
            .zip(loads)
            .map(
                |(((((bodies, aux), listed), columns), moments), loads)| Particles {
                    bodies,
                    aux,
                    listed: &*listed,
                    columns: &*columns,
                    moments,
                    loads: &*loads,
                },
            );
        let mut jobs: heapless::Vec<AssembleJob<'_>, MAX_CHUNKS> = particles
            .zip(slots)
            .zip(walls)
            .zip(bonds)
            .enumerate()
            .map(|(t, (((particles, slots), walls), bonds))| AssembleJob {
                range: t,
                start: bounds[t] as u32,
                span: spans[t],
                pair_base: row_bounds[t] as u32,
                wall_base: wall_bounds[t] as u32,
                p: particles,
                slots,
                bonds,
                walls,
                stats: AssembleStats::default(),
                breaks: BreakLog::default(),
            })
            .collect();
        let cross_out: &[PairOut] = &self.pair_out[..windows.total];
        let by_j: &[u32] = self.pairs_by_j.get(..pair_count).unwrap_or(&[]);
        exec.run(Phase::Assembly, &mut jobs, &|job| {
            assemble::assemble(job, cross_out, &windows, by_j, &shared);
        });

        let broken_pairs = broken_pairs(&cross_breaks, jobs.iter().map(|j| &j.breaks));
        let timed = cross_timed && exec.busy_ns(Phase::Assembly, &mut busy[..jobs.len()]);
        for (b, c) in busy.iter_mut().zip(cross_busy) {
            *b += c;
        }
        self.s.cut.record(
            jobs.iter()
                .zip(cross_touches)
                .map(|(j, c)| c + j.stats.pairs.contacts + j.stats.bonds.bonds),
            timed.then_some(&busy[..jobs.len()]),
        );
        let mut g = AssembleStats::default();
        for job in &jobs {
            let s = &job.stats;
            pair_stats.merge(&s.pairs);
            bond_events.merge(&s.bonds);
            g.wall_contacts += s.wall_contacts;
            if s.max_wall_overlap_ratio > g.max_wall_overlap_ratio {
                g.max_wall_overlap_ratio = s.max_wall_overlap_ratio;
                g.worst_wall_particle = s.worst_wall_particle;
            }
            g.moved.merge(&s.moved);
            if g.non_finite == 0 {
                g.non_finite = s.non_finite;
            }
            g.inside_prisms += s.inside_prisms;
            if g.crossed.0 == 0 {
                g.crossed = s.crossed;
            }
        }
        drop(jobs);

        self.s.moved = g.moved;
        let (max_overlap_ratio, worst) = if g.max_wall_overlap_ratio > pair_stats.max_overlap_ratio
        {
            (g.max_wall_overlap_ratio, g.worst_wall_particle)
        } else {
            (pair_stats.max_overlap_ratio, pair_stats.worst_particle)
        };
        self.s.worst_overlap = worst;
        // Ranges are in storage order: the first found is the smallest index.
        self.s.broken = if pair_stats.coincident != 0 {
            Some((pair_stats.coincident - 1, Cause::Coincident))
        } else if g.crossed.0 != 0 {
            let (k, wall) = (g.crossed.0 - 1, g.crossed.1);
            let prism = matches!(
                params.walls.get(wall as usize).map(|w| w.shape),
                Some(crate::params::Shape::Prism { .. })
            );
            let cause = if prism {
                Cause::ThroughPrism { wall }
            } else {
                Cause::ThroughWall { wall }
            };
            Some((k, cause))
        } else {
            None
        };
        if g.non_finite != 0 {
            return Err(Error::Unstable {
                step: self.s.step + u64::from(kick),
                particle: self.aux[g.non_finite as usize - 1].id,
                cause: Cause::NonFinite,
            });
        }
        self.record_breaks(params, bond_events.broken, kick, broken_pairs.as_deref());
        self.s.bonds_broken += u64::from(bond_events.broken);
        self.s.bonds_formed += u64::from(bond_events.formed);
        Ok(StepStats {
            bonds: bond_events.bonds,
            bonds_broken: bond_events.broken,
            bonds_formed: bond_events.formed,
            contacts: pair_stats.contacts,
            wall_contacts: g.wall_contacts,
            max_overlap_ratio,
            rebuilt: false,
            centres_inside_prisms: g.inside_prisms,
        })
    }
}

/// The [`Span`]s of the last cut, and the cut and list build they were found for.
#[derive(Clone, Debug, Default)]
struct SpanCache {
    spans: heapless::Vec<Span, MAX_CHUNKS>,
    key: Option<(heapless::Vec<usize, { MAX_CHUNKS + 1 }>, u64)>,
}

impl World<'_> {
    /// The cut of the particles into at most `chunks` ranges (fewer when the outputs of
    /// the cross pairs would not fit: the bits are the same for any number), the first
    /// row of each range and the end of the rows (pair numbers), and where the cross
    /// pairs' outputs go. The number of ranges is found once per list build, thread count
    /// and output capacity; with `chunks` ranges the outputs needed are kept
    /// ([`World::cross_pairs_wanted`]).
    fn fitting_cut(&mut self, chunks: usize) -> (Bounds, Bounds, CrossWindows) {
        let n = self.s.len;
        let pair_count = self.s.lists.pair_count;
        let chunks = chunks.clamp(1, MAX_CHUNKS);
        // Without the transpose index (not held, or not built since it was added) the
        // world steps on one range; the outputs `chunks` ranges want are still found.
        let indexed = self.s.lists.indexed;
        let key = (self.s.list_builds, chunks, self.pair_out.len(), indexed);
        let mut k = match self.s.fit {
            Some((fitted, k)) if fitted == key => k,
            _ => chunks,
        };
        loop {
            let bounds = self
                .s
                .cut
                .bounds(&self.aux[..n], pair_count, k, self.s.list_builds);
            let rows = first_slots(&bounds, &self.aux[..n], pair_count, |a| a.pairs.0);
            self.refresh_spans(&bounds);
            let windows = CrossWindows::new(&self.s.spans.spans, &rows, &self.aux[..n]);
            if k == chunks {
                self.s.cross_wanted = windows.total;
            }
            if (indexed && windows.total <= self.pair_out.len()) || k == 1 {
                self.s.fit = Some((key, k));
                return (bounds, rows, windows);
            }
            k = if indexed { k - 1 } else { 1 };
        }
    }

    /// Find the spans of the cut `bounds` if the lists or the cut changed since they were
    /// last found.
    fn refresh_spans(&mut self, bounds: &[usize]) {
        let key = (
            bounds
                .iter()
                .copied()
                .collect::<heapless::Vec<usize, { MAX_CHUNKS + 1 }>>(),
            self.s.list_builds,
        );
        if self.s.spans.key.as_ref() != Some(&key) {
            let pairs = &self.pairs[..self.s.lists.pair_count];
            let aux = &self.aux[..self.s.len];
            assemble::cross_spans(pairs, aux, bounds, &mut self.s.spans.spans);
            self.s.spans.key = Some(key);
        }
    }

    /// The fused drift's first part: kick-drift the particles cross pairs read (the head
    /// and tail of every range, in parallel over ranges; the spans must be current).
    fn drift_spans<E: Executor>(&mut self, exec: &E, bounds: &[usize], shared: &Shared<'_>) {
        if bounds.len() <= 2 {
            return; // a single range: no cross pairs, everything drifts in the assembly
        }
        let n = self.s.len;
        let bodies = split_at_bounds(&mut self.bodies[..n], bounds);
        let aux = split_at_bounds(&mut self.aux[..n], bounds);
        let moments = chunks_if(self.moments, shared.bond.is_some(), bounds);
        let mut jobs: heapless::Vec<PreDrift<'_>, MAX_CHUNKS> = heapless::Vec::new();
        for (t, ((b, a), m)) in bodies.into_iter().zip(aux).zip(moments).enumerate() {
            let span = self.s.spans.spans[t];
            let len = b.len();
            let head = (span.head as usize).saturating_sub(bounds[t]).min(len);
            let tail = (span.tail as usize)
                .saturating_sub(bounds[t])
                .clamp(head, len);
            let (head_bodies, rest) = b.split_at_mut(head);
            let tail_bodies = &mut rest[tail - head..];
            let (head_aux, rest) = a.split_at_mut(head);
            let tail_aux = &mut rest[tail - head..];
            let tail_moments = m.get_mut(tail..).unwrap_or(&mut []);
            let _ = jobs.push(PreDrift {
                head_bodies,
                head_aux,
                tail_bodies,
                tail_aux,
                tail_moments,
            });
        }
        let (gravity, dt) = (shared.gravity, shared.dt);
        exec.run(Phase::PreDrift, &mut jobs, &|job| {
            assemble::pre_drift(job, gravity, dt);
        });
    }
}

/// The pair numbers of every bond broken this step, ascending (the pair-table order), from
/// each range's logs of its cross pairs and its internal pairs; `None` when a log
/// overflowed or they are more than [`MAX_BREAKS`] (then the table is scanned instead).
fn broken_pairs<'l>(
    cross: &[BreakLog],
    internal: impl Iterator<Item = &'l BreakLog>,
) -> Option<heapless::Vec<u32, MAX_BREAKS>> {
    let mut out = heapless::Vec::new();
    for (c, i) in cross.iter().zip(internal) {
        if c.overflow || i.overflow {
            return None;
        }
        // Both logs are ascending and belong to the same rows: merge them.
        let (mut a, mut b) = (c.pairs.iter().peekable(), i.pairs.iter().peekable());
        loop {
            let next = match (a.peek(), b.peek()) {
                (Some(&&x), Some(&&y)) => {
                    if x < y {
                        a.next();
                        x
                    } else {
                        b.next();
                        y
                    }
                }
                (Some(&&x), None) => {
                    a.next();
                    x
                }
                (None, Some(&&y)) => {
                    b.next();
                    y
                }
                (None, None) => break,
            };
            out.push(next).ok()?;
        }
    }
    Some(out)
}

/// The first table slot of each range of the cut `bounds` (the first slot of its first
/// particle, `first(aux)`; `count` for a range starting past the particles).
fn first_slots(bounds: &[usize], aux: &[Aux], count: usize, first: impl Fn(&Aux) -> u32) -> Bounds {
    bounds
        .iter()
        .map(|&b| aux.get(b).map_or(count, |a| first(a) as usize))
        .collect()
}

/// The parts of `table` at the ranges `bounds` (which start at 0) when it is `held`, or
/// one empty slice per range when it is not (the bonds and bond moments without cohesion,
/// the loads when no particle has one, the columns without the transpose index).
fn chunks_if<'t, T>(
    table: &'t mut [T],
    held: bool,
    bounds: &[usize],
) -> heapless::Vec<&'t mut [T], MAX_CHUNKS> {
    if held {
        let count = bounds.last().copied().unwrap_or(0);
        split_at_bounds(&mut table[..count], bounds)
    } else {
        let mut out = heapless::Vec::new();
        for _ in 1..bounds.len() {
            let _ = out.push(&mut [][..]);
        }
        out
    }
}

impl World<'_> {
    /// How far apart (m) two bonded particles can get before their bond must break: the
    /// largest stretch σc/k̄ₙ over the radii present. Pairs that close are kept listed.
    fn bond_reach(&self, params: &Params) -> Real {
        let Some(bond) = params.bond else { return 0.0 };
        let law = BondLaw::new(bond, &params.contact);
        let r_max = self
            .live_bodies()
            .iter()
            .fold(0.0, |m: Real, b| if b.radius > m { b.radius } else { m });
        if r_max == 0.0 {
            return 0.0;
        }
        let g = law.geometry(r_max, r_max);
        bond.tensile_strength / g.kn
    }
}

impl World<'_> {
    /// List the bonds that broke this step: a serial pass over the pair table in pair order
    /// (the same for any thread count), only when some broke; at most `MAX_BREAKS` kept.
    ///
    /// `listed`, when given, holds the pair numbers of every bond broken this step in
    /// ascending order, and only those pairs are visited (the same records, fewer reads).
    fn record_breaks(&mut self, params: &Params, broken: u32, kick: bool, listed: Option<&[u32]>) {
        self.s.breaks.clear();
        self.s.breaks_dropped = 0;
        if broken == 0 || self.bonds.is_empty() {
            return;
        }
        let step = self.s.step + u64::from(kick);
        let images = neighbor::image_shifts(&params.domain);
        let count = self.s.lists.pair_count;
        let all = 0..count as u32;
        let visit: &mut dyn Iterator<Item = u32> = match listed {
            Some(pairs) => &mut pairs.iter().copied(),
            None => &mut all.into_iter(),
        };
        for k in visit {
            let (slot, bond) = (&self.pairs[k as usize], &mut self.bonds[k as usize]);
            if bond.state != crate::bond::JUST_BROKEN {
                continue;
            }
            bond.state = crate::bond::BROKEN;
            let (i, j) = (
                neighbor::row_of(&self.aux[..self.s.len], k as usize),
                slot.j() as usize,
            );
            let (a, b) = (&self.bodies[i], &self.bodies[j]);
            let del = a.x - (b.x + images[slot.image()]);
            let at = a.x - del * (a.radius / (a.radius + b.radius));
            let (ia, ib) = (self.aux[i].id, self.aux[j].id);
            let record = BondBreak {
                step,
                particles: if ia < ib { [ia, ib] } else { [ib, ia] },
                wall: None,
                position: math::array(at),
            };
            if self.s.breaks.push(record).is_err() {
                self.s.breaks_dropped += 1;
            }
        }
        let wall_base = self.s.lists.wall_half * (self.walls.len() / 2);
        let walls_now = wall::walls_at(params, self.s.time);
        for slot in &mut self.walls[wall_base..wall_base + self.s.lists.wall_count] {
            if slot.bond.state != crate::bond::JUST_BROKEN {
                continue;
            }
            slot.bond.state = crate::bond::BROKEN;
            let b = &self.bodies[slot.particle as usize];
            let Some(foot) = walls_now
                .get(slot.wall as usize)
                .and_then(|w| w.closest(b.x))
                .map(|c| c.foot(b.x))
            else {
                continue;
            };
            let id = self.aux[slot.particle as usize].id;
            let record = BondBreak {
                step,
                particles: [id, id],
                wall: Some(slot.wall),
                position: math::array(foot),
            };
            if self.s.breaks.push(record).is_err() {
                self.s.breaks_dropped += 1;
            }
        }
    }
}
