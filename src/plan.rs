//! A run, packed once for every backend: paths on the integrator clock,
//! tables flattened, load-curve slots resolved, channels by index.

use crate::curves::Tables;
use crate::error::Result;
use crate::model::{
    CurveSlot, LoadCurve, ModelId, CURVE_CONSTANT, CURVE_EXPONENTIAL, CURVE_TABLE, CURVE_ZERO,
    MAX_CURVE_SLOTS,
};
use crate::paths::{PackedPath, PathSet};
use crate::population::Population;
use crate::protocol::{Integrator, Protocol};

/// One population and protocol, packed.
#[derive(Debug, Clone)]
pub struct Plan<'a> {
    /// The population.
    pub pop: &'a Population,
    /// The model.
    pub model: ModelId,
    /// Muscles.
    pub n: usize,
    /// Time steps.
    pub steps: u32,
    /// Substeps per step.
    pub substeps: u32,
    /// Time step \[s\].
    pub dt: f64,
    /// Substep \[s\].
    pub h: f64,
    /// Integrator.
    pub integrator: Integrator,
    /// Record every this many steps.
    pub every: u32,
    /// Number of trajectory records (0 when no channel is recorded).
    pub n_records: u32,
    /// Recorded channel indices.
    pub channels: Vec<usize>,
    /// Length paths: one (shared) or one per muscle.
    pub length: Vec<PackedPath<f64>>,
    /// Drive paths: one (shared) or one per muscle.
    pub drive: Vec<PackedPath<f64>>,
    /// All tables (path tables and load curves).
    pub tables: Tables,
    /// Load-curve slots.
    pub slots: [CurveSlot<f64>; MAX_CURVE_SLOTS],
    /// Mechanical loads: none, one (shared) or one per muscle.
    pub loads: Vec<PackedLoad<f64>>,
}

/// Declares [`PackedLoad`] once: the struct, [`LOAD_FIELDS`] (its field
/// order, which is the order of its words in the GPU's path buffer),
/// `cast`, `words` and the WGSL `struct Load` with its loader
/// ([`load_wgsl`]).
macro_rules! packed_load {
    ($( #[doc = $doc:literal] $field:ident, )*) => {
        /// A mechanical load on the integrator clock (`t_step` in substeps); the
        /// numbers of [`crate::protocol::Load`], `force_after` resolved.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct PackedLoad<T> {
            $( #[doc = $doc] pub $field: T, )*
        }
        /// The fields of [`PackedLoad`] in order (the WGSL `Load`'s, and the
        /// words of a packed load).
        pub const LOAD_FIELDS: &[&str] = &[$(stringify!($field)),*];
        impl PackedLoad<f64> {
            /// Narrows to `T`.
            pub fn cast<T: crate::real::Real>(&self) -> PackedLoad<T> {
                PackedLoad { $( $field: T::c(self.$field), )* }
            }
            /// The numbers in WGSL `Load` field order.
            pub fn words(&self) -> [f64; LOAD_WORDS] {
                [$( self.$field ),*]
            }
        }
    };
}

packed_load! {
    /// Point mass \[kg\].
    mass,
    /// Initial length \[m\].
    x0,
    /// Initial velocity [m/s].
    v0,
    /// External force before the step \[N\].
    force,
    /// External force from the step on \[N\].
    force_after,
    /// Step time \[substeps\].
    t_step,
    /// Gravity along the line [m/s²].
    gravity,
    /// Spring stiffness [N/m].
    stiffness,
    /// Spring rest position \[m\].
    rest,
    /// Damping [N s/m].
    damping,
}

/// Number of numbers in one packed load.
pub const LOAD_WORDS: usize = LOAD_FIELDS.len();

/// The WGSL twin of [`PackedLoad`] (`struct Load`, f32 fields) and its
/// loader `load_load(base, stride, idx)`: word `w` of the load of muscle
/// `idx` at `paths[base + w * stride + idx]` (what `pack_soa` writes).
pub fn load_wgsl() -> String {
    let mut s =
        String::from("// a mechanical load (twin of PackedLoad in src/plan.rs)\nstruct Load {\n");
    for f in LOAD_FIELDS {
        s.push_str(&format!("    {f}: f32,\n"));
    }
    s.push_str("}\nfn load_load(base: u32, stride: u32, idx: u32) -> Load {\n    var ld: Load;\n");
    for (w, f) in LOAD_FIELDS.iter().enumerate() {
        s.push_str(&format!(
            "    ld.{f} = bitcast<f32>(paths[base + {w}u * stride + idx]);\n"
        ));
    }
    s.push_str("    return ld;\n}\n");
    s
}

impl PackedLoad<f64> {
    /// Packs a load onto the clock of substep `h` \[s\].
    pub fn pack(l: &crate::protocol::Load, h: f64) -> Self {
        PackedLoad {
            mass: l.mass,
            x0: l.x0,
            v0: l.v0,
            force: l.force,
            force_after: l.force_after.unwrap_or(l.force),
            t_step: crate::paths::to_clock(l.t_step, h),
            gravity: l.gravity,
            stiffness: l.stiffness,
            rest: l.rest,
            damping: l.damping,
        }
    }
}

impl<'a> Plan<'a> {
    /// Validates the protocol against the population and packs both.
    pub fn new(pop: &'a Population, proto: &Protocol) -> Result<Self> {
        proto.validate(pop)?;
        let steps = proto.steps()?;
        let substeps = proto.substeps_for(pop);
        let h = proto.dt / substeps as f64;
        let info = pop.model().info();
        let mut tables = Tables::default();
        let mut pack = |set: &PathSet| -> Vec<PackedPath<f64>> {
            (0..set.len())
                .map(|k| set.get(k).pack(h, &mut tables))
                .collect()
        };
        let length = pack(&proto.length);
        let drive = pack(&proto.drive);
        let mut slots = [CurveSlot {
            mode: CURVE_ZERO,
            off: 0,
            len: 0,
            value: 0.0,
        }; MAX_CURVE_SLOTS];
        for (k, c) in pop.curves().iter().enumerate() {
            slots[k] = match c {
                LoadCurve::Constant(v) => CurveSlot {
                    mode: CURVE_CONSTANT,
                    off: 0,
                    len: 0,
                    value: *v,
                },
                LoadCurve::Named(n) if n == "exponential" => CurveSlot {
                    mode: CURVE_EXPONENTIAL,
                    off: 0,
                    len: 0,
                    value: 0.0,
                },
                LoadCurve::Named(_) => CurveSlot {
                    mode: CURVE_ZERO,
                    off: 0,
                    len: 0,
                    value: 0.0,
                },
                LoadCurve::Table { x, y } => {
                    let off = tables.push(x, y);
                    CurveSlot {
                        mode: CURVE_TABLE,
                        off,
                        len: x.len(),
                        value: 0.0,
                    }
                }
            };
        }
        let loads = match &proto.load {
            None => Vec::new(),
            Some(crate::protocol::LoadSet::Shared(l)) => vec![PackedLoad::pack(l, h)],
            Some(crate::protocol::LoadSet::PerMuscle(v)) => {
                v.iter().map(|l| PackedLoad::pack(l, h)).collect()
            }
        };
        let channels = proto
            .record
            .channels
            .iter()
            .map(|c| info.channel_index(c))
            .collect::<Result<Vec<_>>>()?;
        let every = proto.record.every.max(1);
        let n_records = if channels.is_empty() {
            0
        } else {
            steps / every + 1
        };
        Ok(Plan {
            pop,
            model: pop.model(),
            n: pop.len(),
            steps,
            substeps,
            dt: proto.dt,
            h,
            integrator: proto.integrator,
            every,
            n_records,
            channels,
            length,
            drive,
            tables,
            slots,
            loads,
        })
    }

    /// Load of muscle `i`, if the protocol has loads.
    pub fn load_of(&self, i: usize) -> Option<&PackedLoad<f64>> {
        match self.loads.len() {
            0 => None,
            1 => Some(&self.loads[0]),
            _ => Some(&self.loads[i]),
        }
    }

    /// Record times \[s\].
    pub fn record_times(&self) -> Vec<f64> {
        (0..self.n_records)
            .map(|r| (r * self.every) as f64 * self.dt)
            .collect()
    }

    /// Length path of muscle `i`.
    pub fn length_of(&self, i: usize) -> &PackedPath<f64> {
        &self.length[if self.length.len() == 1 { 0 } else { i }]
    }
    /// Drive path of muscle `i`.
    pub fn drive_of(&self, i: usize) -> &PackedPath<f64> {
        &self.drive[if self.drive.len() == 1 { 0 } else { i }]
    }
}
