//! WGSL text helpers: literals, constant lines and the parameter field
//! names, shared by every module that writes WGSL (the driver's prelude in
//! [`crate::shader`], the chain's, the models' `params!` test). The bottom
//! layer: it depends on nothing in the crate.

/// WGSL field name of a parameter in the generated `Params` struct: the
/// lower-case name (`K_se` → `k_se`).
pub fn param_field_name(name: &str) -> String {
    name.to_ascii_lowercase()
}

/// A WGSL f32 literal of `v`.
pub(crate) fn f32_lit(v: f64) -> String {
    let s = format!("{:?}", v as f32);
    if s.contains('.') || s.contains('e') {
        s
    } else {
        format!("{s}.0")
    }
}

/// `[("NAME", NAME as u32), …]` from a list of Rust constants, each named
/// once (`NAME = expr` for a value that is not a constant of that name),
/// for [`u32_consts`].
#[macro_export]
#[doc(hidden)]
macro_rules! wgsl_consts {
    (@value $name:ident) => { $name as u32 };
    (@value $name:ident = $e:expr) => { ($e) as u32 };
    ($($name:ident $(= $e:expr)?),* $(,)?) => {
        [$( (stringify!($name), $crate::wgsl_consts!(@value $name $(= $e)?)) ),*]
    };
}

/// WGSL `const NAME: u32 = v;` lines.
pub(crate) fn u32_consts(list: &[(&str, u32)]) -> String {
    list.iter()
        .map(|(n, v)| format!("const {n}: u32 = {v}u;\n"))
        .collect()
}

/// WGSL `const NAME: f32 = v;` lines.
pub(crate) fn f32_consts(list: &[(&str, f64)]) -> String {
    list.iter()
        .map(|(n, v)| format!("const {n}: f32 = {};\n", f32_lit(*v)))
        .collect()
}
