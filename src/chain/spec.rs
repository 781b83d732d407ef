//! Spec files of the chain (TOML), parsed here so that the main spec parser
//! only has to route `model = "gunther2012-chain"`.
//!
//! ```toml
//! model = "gunther2012-chain"
//! muscles = 6
//! preset = "small"            # optional: "small" (default values) or "big"
//!
//! [params]                    # optional: scalar, or an array of length `muscles`
//! I_M = [1, 2, 4, 8, 16, 32]  # CEs per chain (1..32)
//!
//! [protocol]
//! duration = 1e-3             # s
//! dt = 1e-6                   # s, output step
//! substeps = 8                # optional (8): fixed ROS2 steps per dt (cpu-f32, gpu)
//! rtol = 1e-9                 # optional (1e-9): adaptive reference (cpu-f64)
//! atol = 1e-9                 # optional (1e-9): × l_M_opt and × v_M_max
//!
//! [protocol.record]           # optional: trajectories
//! channels = ["v_free", "f_fixed", "mu_eff"]   # also a_free, l_m, l_ce, f_ce, v_ce
//! every = 1                   # output steps
//! ```

use super::{ChainPopulation, ChainProtocol, CHAIN_ID};
use crate::error::{Error, Result};
use toml::{Table, Value};

/// A parsed chain spec.
#[derive(Debug, Clone)]
pub struct ChainSpec {
    /// The population.
    pub population: ChainPopulation,
    /// The protocol.
    pub protocol: ChainProtocol,
}

/// True if the TOML text names the chain model (`model = "gunther2012-chain"`).
pub fn is_chain_spec(text: &str) -> bool {
    text.parse::<Table>()
        .ok()
        .and_then(|t| {
            t.get("model")
                .and_then(|v| v.as_str().map(|s| s == CHAIN_ID))
        })
        .unwrap_or(false)
}

/// Reads a chain spec from a file.
pub fn from_file(path: impl AsRef<std::path::Path>) -> Result<ChainSpec> {
    let p = path.as_ref();
    from_str(&crate::error::read_text(p)?)
}

fn num(v: &Value, key: &str) -> Result<f64> {
    match v {
        Value::Float(f) => Ok(*f),
        Value::Integer(i) => Ok(*i as f64),
        _ => Err(Error::Spec(format!("`{key}` must be a number, got {v}"))),
    }
}

fn unknown(t: &Table, known: &[&str], at: &str) -> Result<()> {
    for k in t.keys() {
        if !known.contains(&k.as_str()) {
            return Err(Error::Spec(format!(
                "unknown key `{at}{k}` (known: {})",
                known.join(", ")
            )));
        }
    }
    Ok(())
}

/// Parses a chain spec; every error names the key (or muscle and field).
pub fn from_str(text: &str) -> Result<ChainSpec> {
    let t: Table = text
        .parse()
        .map_err(|e: toml::de::Error| Error::Spec(e.to_string()))?;
    from_table(t)
}

/// Builds a chain spec from its parsed TOML table (the route of
/// [`crate::spec::load`]: the file is read and parsed once).
pub fn from_table(t: Table) -> Result<ChainSpec> {
    unknown(
        &t,
        &["model", "muscles", "preset", "params", "protocol"],
        "",
    )?;
    match t.get("model").and_then(|v| v.as_str()) {
        Some(CHAIN_ID) => {}
        other => {
            return Err(Error::Spec(format!(
                "`model` must be \"{CHAIN_ID}\", got {other:?}"
            )))
        }
    }
    let n = match t.get("muscles") {
        None => 1,
        Some(Value::Integer(i)) if *i >= 1 => *i as usize,
        Some(v) => {
            return Err(Error::Spec(format!(
                "`muscles` must be an integer >= 1, got {v}"
            )))
        }
    };
    // parameters, two states per CE element (up to 4 here) and the results
    crate::limits::check_population(
        "muscles",
        n as u64,
        crate::limits::bytes_per_muscle(32, 8, 0),
    )?;
    let mut pop = ChainPopulation::new(n);
    if let Some(p) = t.get("preset") {
        let name = p
            .as_str()
            .ok_or_else(|| Error::Spec("`preset` must be a string".into()))?;
        pop.apply_preset(name)?;
    }
    if let Some(p) = t.get("params") {
        let p = p
            .as_table()
            .ok_or_else(|| Error::Spec("`params` must be a table".into()))?;
        for (k, v) in p {
            let key = format!("params.{k}");
            let vals = match v {
                Value::Array(a) => a.iter().map(|x| num(x, &key)).collect::<Result<Vec<_>>>()?,
                x => vec![num(x, &key)?],
            };
            pop.set(k, &vals)?;
        }
    }
    let pt = t
        .get("protocol")
        .and_then(|v| v.as_table())
        .ok_or_else(|| Error::Spec("missing table `[protocol]` (duration, dt)".into()))?;
    unknown(
        pt,
        &["duration", "dt", "substeps", "rtol", "atol", "record"],
        "protocol.",
    )?;
    let get = |k: &str| -> Result<Option<f64>> {
        pt.get(k)
            .map(|v| num(v, &format!("protocol.{k}")))
            .transpose()
    };
    let duration =
        get("duration")?.ok_or_else(|| Error::Spec("missing `protocol.duration` [s]".into()))?;
    let dt = get("dt")?.ok_or_else(|| Error::Spec("missing `protocol.dt` [s]".into()))?;
    let mut proto = ChainProtocol::new(duration, dt);
    if let Some(s) = get("substeps")? {
        if s < 1.0 || s.fract() != 0.0 || s > 1e5 {
            return Err(Error::setting(
                "protocol.substeps",
                format!("must be an integer in [1, 100000], got {s}"),
            ));
        }
        proto.substeps = s as u32;
    }
    if let Some(x) = get("rtol")? {
        proto.rtol = x;
    }
    if let Some(x) = get("atol")? {
        proto.atol = x;
    }
    if let Some(r) = pt.get("record") {
        let r = r
            .as_table()
            .ok_or_else(|| Error::Spec("`protocol.record` must be a table".into()))?;
        unknown(r, &["channels", "every"], "protocol.record.")?;
        if let Some(c) = r.get("channels") {
            let a = c.as_array().ok_or_else(|| {
                Error::Spec("`protocol.record.channels` must be an array of names".into())
            })?;
            proto.channels = a
                .iter()
                .map(|x| {
                    x.as_str().map(String::from).ok_or_else(|| {
                        Error::Spec("`protocol.record.channels`: names are strings".into())
                    })
                })
                .collect::<Result<_>>()?;
        }
        if let Some(e) = r.get("every") {
            match e {
                Value::Integer(i) if *i >= 1 && *i <= u32::MAX as i64 => proto.every = *i as u32,
                v => {
                    return Err(Error::setting(
                        "protocol.record.every",
                        format!("must be an integer >= 1, got {v}"),
                    ))
                }
            }
        }
    }
    pop.validate()?;
    proto.validate()?;
    Ok(ChainSpec {
        population: pop,
        protocol: proto,
    })
}
