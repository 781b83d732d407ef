//! The model zoo. Each model is a Rust module here, its one source: its
//! WGSL and its gradient WGSL are generated from it ([`crate::trace`]). The
//! `registry!` invocation in this file is the one list of them.
//!
//! Adding a model means: its Rust file `src/models/NAME.rs` (a type that
//! implements [`crate::model::Model`], with its data declared beside its
//! maths: [`crate::params!`], its constants, `STATES`, `CHANNELS`, `CURVES`,
//! `PRESETS`, `wgsl_consts()` and the `INFO` description), and one registry
//! line:
//!
//! ```text
//! /// S1: three-element Hill model (Martins et al. 1998; seed 000).
//! Martins1998 => "martins1998", martins1998::Martins1998;
//! ```
//!
//! (doc comment, `ModelId` variant, stable id, module and type). The
//! equations of each model are in `docs/models/`.

/// Generates, from one line per model: the `pub mod` declarations, `enum
/// ModelId` (with the lines' docs), [`MODEL_IDS`], [`ModelId::ALL`], the
/// file table ([`ModelId::rust_file`]) and the crate's `with_model!`
/// dispatch macro.
macro_rules! registry {
    // the `$` token, passed in so that the generated `with_model!` can have
    // metavariables of its own
    (@with_dollar ($d:tt)
        $(
            $(#[doc = $doc:literal])*
            $variant:ident => $id:literal, $module:ident :: $ty:ident;
        )*
    ) => {
        $( pub mod $module; )*

        /// The models hillbatch knows, by stable id (the registry in
        /// `src/models/mod.rs`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum ModelId {
            $( $(#[doc = $doc])* $variant, )*
        }

        /// All model ids, in `hillbatch models` order.
        pub const MODEL_IDS: &[&str] = &[ $( $id, )* ];

        impl ModelId {
            /// All models, in `hillbatch models` order.
            pub const ALL: [ModelId; MODEL_IDS.len()] = [ $( ModelId::$variant, )* ];

            /// The model's Rust file, relative to the crate root.
            pub const fn rust_file(self) -> &'static str {
                match self {
                    $( ModelId::$variant => concat!("src/models/", stringify!($module), ".rs"), )*
                }
            }
        }

        /// Calls `$body` with `$M` bound to the model type of `$id` (a
        /// [`ModelId`]): `with_model!(id, M => M::info())`.
        macro_rules! with_model {
            ($d id:expr, $d M:ident => $d body:expr) => {
                match $d id {
                    $(
                        $crate::models::ModelId::$variant => {
                            type $d M = $crate::models::$module::$ty;
                            $d body
                        }
                    )*
                }
            };
        }
        pub(crate) use with_model;
    };
    ($($line:tt)*) => { registry! { @with_dollar ($) $($line)* } };
}

registry! {
    /// S1: three-element Hill model (Martins et al. 1998; seed 000).
    Martins1998 => "martins1998", martins1998::Martins1998;
    /// S2: LS-DYNA *MAT_SPRING_MUSCLE, material type 15 (seed 001).
    LsdynaMat15 => "lsdyna-mat15", lsdyna_mat15::LsdynaMat15;
    /// S4: linear Hill model, COMSOL gastrocnemius (seed 002).
    LinearHill => "linear-hill", linear_hill::LinearHill;
    /// A1: DeGroote–Fregly 2016 (OpenSim `DeGrooteFregly2016Muscle`).
    DeGroote2016 => "degroote2016", degroote2016::DeGroote2016;
    /// A2: Thelen 2003 (OpenSim `Thelen2003Muscle`).
    Thelen2003 => "thelen2003", thelen2003::Thelen2003;
    /// A3: MuJoCo's muscle (`mju_muscleGain`, `mju_muscleBias`, `mju_muscleDynamics`).
    Mujoco => "mujoco", mujoco::Mujoco;
    /// A4: Haeufle et al. 2014 (Günther group), with Hatze activation.
    Haeufle2014 => "haeufle2014", haeufle2014::Haeufle2014;
    /// A5: Millard 2012 (OpenSim `Millard2012EquilibriumMuscle`).
    Millard2012 => "millard2012", millard2012::Millard2012;
    /// S3: LifeMOD simple muscle (seed 004).
    LifemodSimple => "lifemod-simple", lifemod_simple::LifemodSimple;
    /// S3: LifeMOD open-loop Hill muscle (seed 004).
    LifemodHill => "lifemod-hill", lifemod_hill::LifemodHill;
    /// S3: LifeMOD closed-loop (PID) muscle (seed 004).
    LifemodPid => "lifemod-pid", lifemod_pid::LifemodPid;
}

// the parts the LifeMOD muscles share (not a model of its own)
pub mod lifemod_common;

/// The model id of the Günther et al. 2012 CE chain ([`crate::chain`], its
/// own engine, not a [`ModelId`]): declared here, beside [`MODEL_IDS`], so
/// that every id has one home below the layers that name them (the chain
/// re-exports it as `chain::CHAIN_ID`).
pub const CHAIN_ID: &str = "gunther2012-chain";

/// A set of twin functions of the engine (not of a model: those are
/// generated): every function named `prefix*` in the Rust file has a WGSL
/// function of the same name in the hand-written WGSL file, and back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Twin {
    /// Prefix of the function names.
    pub prefix: &'static str,
    /// The Rust file, relative to the crate root.
    pub rust_file: &'static str,
    /// The WGSL file, relative to the crate root.
    pub wgsl_file: &'static str,
}

/// The engine's twins (curves, paths, integrators).
pub const SHARED_TWINS: &[Twin] = &[
    Twin {
        prefix: "curve_lookup",
        rust_file: "src/curves.rs",
        wgsl_file: "shaders/paths.wgsl",
    },
    Twin {
        prefix: "eval_path",
        rust_file: "src/paths.rs",
        wgsl_file: "shaders/paths.wgsl",
    },
    Twin {
        prefix: "step_increment",
        rust_file: "src/integrate.rs",
        wgsl_file: "shaders/integrate.wgsl",
    },
    Twin {
        prefix: "compensated_add",
        rust_file: "src/integrate.rs",
        wgsl_file: "shaders/integrate.wgsl",
    },
    Twin {
        prefix: "load_force",
        rust_file: "src/integrate.rs",
        wgsl_file: "shaders/integrate.wgsl",
    },
    Twin {
        prefix: "held_kind",
        rust_file: "src/integrate.rs",
        wgsl_file: "shaders/integrate.wgsl",
    },
];

/// Every twin set ([`SHARED_TWINS`]).
pub fn twins() -> impl Iterator<Item = Twin> {
    SHARED_TWINS.iter().copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The registry's ids are the models' own, and its files are theirs.
    #[test]
    fn registry_matches_the_models() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for (k, m) in ModelId::ALL.into_iter().enumerate() {
            assert_eq!(m.info().id, MODEL_IDS[k], "{m:?}: id");
            assert!(root.join(m.rust_file()).is_file(), "{m}: {}", m.rust_file());
        }
        for t in twins() {
            assert!(root.join(t.rust_file).is_file(), "{}", t.rust_file);
            assert!(root.join(t.wgsl_file).is_file(), "{}", t.wgsl_file);
        }
    }
}
