//! The chain's card: its model id, parameter table, presets, states and
//! channels, and the checks of a parameter row, apart from the engine so
//! that the layers below the chain ([`crate::results`]'s `EngineId`) read
//! them without depending on it. Re-exported by [`crate::chain`].

use crate::error::{Error, Result};
use crate::model::Preset;

pub use crate::models::CHAIN_ID;

/// Largest number of CEs per chain (GPU arrays are this long).
pub const MAX_CE: usize = 32;

// the parameters (names, SI units, defaults = preset `small`, ranges): the
// index constants `P_*`, `N_PARAMS` and the table `PARAMS`
crate::params! {
    P_M m = ("M", "kg", 0.0065, 0.0, 1e3, true, "muscle mass, spread over I_M + 1 equal point masses");
    P_F_MAX f_max = ("F_max", "N", 30.0, 0.0, 1e7, true, "maximum isometric force of every CE");
    P_L_M_OPT l_m_opt = ("l_M_opt", "m", 0.015, 0.0, 10.0, true, "optimal muscle length; each CE's is l_M_opt/I_M");
    P_A_REL a_rel = ("A_rel", "1", 0.1, 0.0, 10.0, true, "Hill constant A/F_max (concentric)");
    P_B_REL b_rel = ("B_rel", "1/s", 1.0, 0.0, 1e3, true, "Hill constant B/l_opt (concentric)");
    P_DW_ASC dw_asc = ("dW_asc", "1", 0.35, 0.0, 1e3, true, "width of the ascending force-length branch (choice)");
    P_NU_ASC nu_asc = ("nu_asc", "1", 3.0, 1.0, 10.0, false, "exponent of the ascending branch (choice)");
    P_DW_DES dw_des = ("dW_des", "1", 0.35, 0.0, 1e3, true, "width of the descending force-length branch (choice)");
    P_NU_DES nu_des = ("nu_des", "1", 1.5, 1.0, 10.0, false, "exponent of the descending branch (choice)");
    P_Q q = ("q", "1", 1.0, 0.0, 1.0, true, "activity of every CE (constant)");
    P_S_ECC s_ecc = ("S_ecc", "1", 2.0, 0.0, 100.0, true, "eccentric/concentric F(v) slope ratio at v = 0 (choice)");
    P_F_ECC f_ecc = ("F_ecc", "1", 1.5, 1.0, 10.0, false, "eccentric force asymptote over q f_isom F_max, > 1 (choice)");
    P_I_M i_m = ("I_M", "1", 1.0, 1.0, MAX_CE as f64, false, "number of CEs (integer 1..32)");
    P_FV_LINEAR fv_linear = ("fv_linear", "1", 0.0, 0.0, 1.0, false, "1: force-velocity linearised at v = 0 (seed eq. A.1), 0: hyperbola");
}

/// Presets: the seed's two muscles (section 2).
pub static PRESETS: [Preset; 2] = [
    Preset {
        name: "small",
        doc: "piglet plantar flexors: M = 6.5 g, F_max = 30 N, l_M_opt = 0.015 m (v_M_max = 0.15 m/s)",
        values: &[("M", 0.0065), ("F_max", 30.0), ("l_M_opt", 0.015)],
    },
    Preset {
        name: "big",
        doc: "upscaled: M = 650 g, F_max = 300 N, l_M_opt = 0.15 m (v_M_max = 1.5 m/s)",
        values: &[("M", 0.65), ("F_max", 300.0), ("l_M_opt", 0.15)],
    },
];

/// A recordable quantity: the shared [`crate::model::NamedQuantity`].
pub type ChannelSpec = crate::model::NamedQuantity;

/// The public states whose final values the summaries carry.
pub static STATES: [ChannelSpec; 2] = [
    ChannelSpec {
        name: "v_free",
        unit: "m/s",
        doc: "velocity of the free end (negative when the muscle shortens)",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    },
    ChannelSpec {
        name: "l_m",
        unit: "m",
        doc: "muscle length (position of the free end)",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    },
];

/// Whole-chain channels (ids 0..).
pub static CHANNELS: [ChannelSpec; 5] = [
    ChannelSpec {
        name: "v_free",
        unit: "m/s",
        doc: "velocity of the free end (negative when the muscle shortens)",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    },
    ChannelSpec {
        name: "f_fixed",
        unit: "N",
        doc: "force at the fixed end, F(x = 0) = F of CE 1",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    },
    ChannelSpec {
        name: "mu_eff",
        unit: "kg",
        doc: "effective mass F(x=0)/|acceleration of the free end| (seed eq. 5), sign of the ratio kept",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    },
    ChannelSpec {
        name: "a_free",
        unit: "m/s^2",
        doc: "acceleration of the free end",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    },
    ChannelSpec {
        name: "l_m",
        unit: "m",
        doc: "muscle length (position of the free end)",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    },
];

/// Per-CE channel families: `l_ce` expands to `l_ce_1 … l_ce_K` (K = the
/// largest I_M in the population; NaN for muscles with fewer CEs).
pub static CE_CHANNELS: [ChannelSpec; 3] = [
    ChannelSpec {
        name: "l_ce",
        unit: "m",
        doc: "length of each CE (l_ce_1 at the fixed end)",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    },
    ChannelSpec {
        name: "f_ce",
        unit: "N",
        doc: "force of each CE",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    },
    ChannelSpec {
        name: "v_ce",
        unit: "m/s",
        doc: "velocity of each CE, lengthening > 0",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    },
];

/// Index of a parameter by name (exact, then case-insensitive).
pub fn param_index(name: &str) -> Option<usize> {
    PARAMS.iter().position(|p| p.name == name).or_else(|| {
        PARAMS
            .iter()
            .position(|p| p.name.eq_ignore_ascii_case(name))
    })
}

/// Default parameter values.
pub fn defaults() -> [f64; N_PARAMS] {
    let mut p = [0.0; N_PARAMS];
    for (k, s) in PARAMS.iter().enumerate() {
        p[k] = s.default;
    }
    p
}

/// Preset by name.
pub fn preset(name: &str) -> Result<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name).ok_or_else(|| {
        Error::setting(
            "preset",
            format!("model `{CHAIN_ID}` has no preset `{name}` (it has: small, big)"),
        )
    })
}
/// Checks one value of parameter `k` (range, zero, integer, F_ecc > 1).
pub fn check_param(k: usize, v: f64) -> std::result::Result<(), String> {
    PARAMS[k].check(v)?;
    if (k == P_I_M || k == P_FV_LINEAR) && v.fract() != 0.0 {
        return Err(format!("must be an integer, got {v}"));
    }
    if k == P_F_ECC && v <= 1.0 {
        return Err(format!("must exceed 1, got {v}"));
    }
    Ok(())
}

/// Checks one parameter row: `(field, reason)` of the first bad field.
pub fn check_row(r: &[f64; N_PARAMS]) -> std::result::Result<(), (String, String)> {
    for (k, p) in PARAMS.iter().enumerate() {
        check_param(k, r[k]).map_err(|why| (p.name.to_string(), why))?;
    }
    Ok(())
}

/// The SI unit of a channel name (`v_free`, …, or `l_ce_k` of a family).
pub fn channel_unit(name: &str) -> Option<&'static str> {
    if let Some(c) = CHANNELS.iter().find(|c| c.name == name) {
        return Some(c.unit);
    }
    CE_CHANNELS
        .iter()
        .find(|c| {
            name == c.name
                || name
                    .strip_prefix(c.name)
                    .and_then(|r| r.strip_prefix('_'))
                    .is_some_and(|k| k.parse::<usize>().is_ok())
        })
        .map(|c| c.unit)
}
