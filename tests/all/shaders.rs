//! Shader checks that need no GPU: every model's assembled WGSL module parses
//! and validates with naga, the uniform block's layout matches the Rust
//! struct, the workgroup size and integrator reach WGSL as overrides, the
//! engine's hand-written WGSL mirrors its Rust twins function for function,
//! and no hand-written shader holds a model's function (each model's WGSL
//! is generated from its Rust).

use hillbatch::backend::gpu::{GpuConfig, N_BINDINGS};
use hillbatch::shader::module_source;
use hillbatch::ModelId;
use std::collections::BTreeSet;
use std::mem::{offset_of, size_of};

fn parse(model: ModelId) -> naga::Module {
    let src = module_source(model);
    let module = naga::front::wgsl::parse_str(&src)
        .unwrap_or_else(|e| panic!("{model}: WGSL parse error:\n{}", e.emit_to_string(&src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| {
        panic!(
            "{model}: WGSL validation error:\n{}",
            e.emit_to_string(&src)
        )
    });
    module
}

#[test]
fn every_model_module_validates() {
    for m in ModelId::ALL {
        let module = parse(m);
        assert_eq!(module.entry_points.len(), 1, "{m}: one entry point");
        assert_eq!(module.entry_points[0].name, "main");
        let bindings = module
            .global_variables
            .iter()
            .filter(|(_, g)| g.binding.is_some())
            .count();
        assert_eq!(bindings as u32, N_BINDINGS, "{m}: bindings");
        let overrides: BTreeSet<_> = module
            .overrides
            .iter()
            .filter_map(|(_, o)| o.name.clone())
            .collect();
        assert!(
            overrides.contains("WG_SIZE") && overrides.contains("INTEGRATOR"),
            "{m}: overrides {overrides:?}"
        );
    }
}

#[test]
fn config_layout_matches_rust() {
    let module = parse(ModelId::Martins1998);
    let (members, span) = module
        .types
        .iter()
        .find_map(|(_, t)| match (&t.name, &t.inner) {
            (Some(n), naga::TypeInner::Struct { members, span }) if n == "Config" => {
                Some((members.clone(), *span))
            }
            _ => None,
        })
        .expect("struct Config in types.wgsl");
    assert_eq!(
        span as usize,
        size_of::<GpuConfig>(),
        "size of Config (WGSL) vs GpuConfig (Rust)"
    );
    let rust: &[(&str, usize)] = &[
        ("n", offset_of!(GpuConfig, n)),
        ("steps", offset_of!(GpuConfig, steps)),
        ("substeps", offset_of!(GpuConfig, substeps)),
        ("every", offset_of!(GpuConfig, every)),
        ("n_records", offset_of!(GpuConfig, n_records)),
        ("n_channels", offset_of!(GpuConfig, n_channels)),
        ("has_init", offset_of!(GpuConfig, has_init)),
        ("n_params", offset_of!(GpuConfig, n_params)),
        ("len_base", offset_of!(GpuConfig, len_base)),
        ("len_stride", offset_of!(GpuConfig, len_stride)),
        ("drv_base", offset_of!(GpuConfig, drv_base)),
        ("drv_stride", offset_of!(GpuConfig, drv_stride)),
        ("h", offset_of!(GpuConfig, h)),
        ("inv_h", offset_of!(GpuConfig, inv_h)),
        ("dt", offset_of!(GpuConfig, dt)),
        ("one", offset_of!(GpuConfig, one)),
        ("load_base", offset_of!(GpuConfig, load_base)),
        ("load_stride", offset_of!(GpuConfig, load_stride)),
        ("k_begin", offset_of!(GpuConfig, k_begin)),
        ("k_end", offset_of!(GpuConfig, k_end)),
        ("channels", offset_of!(GpuConfig, channels)),
        ("slots", offset_of!(GpuConfig, slots)),
    ];
    assert_eq!(members.len(), rust.len(), "member count");
    for (m, (name, off)) in members.iter().zip(rust) {
        assert_eq!(m.name.as_deref(), Some(*name), "member order");
        assert_eq!(
            m.offset as usize, *off,
            "offset of `{name}`: WGSL {} vs Rust {off}",
            m.offset
        );
    }
}

fn fn_names(src: &str, prefix: &str) -> BTreeSet<String> {
    src.lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let rest = l
                .strip_prefix("pub fn ")
                .or_else(|| l.strip_prefix("pub(crate) fn "))
                .or_else(|| l.strip_prefix("fn "))?;
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            name.starts_with(prefix).then_some(name)
        })
        .collect()
}

/// The engine's functions exist under the same names in Rust and its
/// hand-written WGSL, and each model's generated part has the driver's
/// entry points.
#[test]
fn wgsl_twins_mirror_rust_functions() {
    // the engine's twin table (src/models/mod.rs)
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let read =
        |f: &str| std::fs::read_to_string(root.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    let sources: Vec<(&str, String, String)> = hillbatch::models::twins()
        .map(|t| (t.prefix, read(t.rust_file), read(t.wgsl_file)))
        .collect();
    let pairs = sources.iter().map(|(p, r, w)| (*p, r.as_str(), w.as_str()));
    for (prefix, rust, wgsl) in pairs {
        let r = fn_names(rust, prefix);
        let w = fn_names(wgsl, prefix);
        assert!(!r.is_empty(), "no `{prefix}*` functions found in Rust");
        assert_eq!(r, w, "`{prefix}*` functions differ between Rust and WGSL");
    }
    // every generated part provides the five entry points the driver calls,
    // and `model_reset` where the model holds values across its
    // evaluations (Model::held_reset; module_source adds an empty one where
    // it is absent): millard2012
    for m in ModelId::ALL {
        let mut w = fn_names(&hillbatch::trace::generated_wgsl(m), "model_");
        let reset = w.remove("model_reset");
        assert_eq!(
            reset,
            m == ModelId::Millard2012,
            "{m}: model_reset present: {reset}"
        );
        let want: BTreeSet<String> = [
            "model_init",
            "model_deriv",
            "model_outputs",
            "model_clamped",
            "model_force_scale",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        assert_eq!(w, want, "{m}: WGSL entry functions");
    }
}

/// The generated prelude loads every parameter of the Rust table, in
/// storage order, into the field of the same name.
#[test]
fn prelude_loads_every_parameter_in_order() {
    for m in ModelId::ALL {
        let pre = hillbatch::shader::prelude(m);
        for (k, p) in m.info().params.iter().enumerate() {
            let f = hillbatch::shader::param_field_name(p.name);
            let field = format!("    {f}: f32,");
            let load = format!("    p.{f} = params[{k}u * n + i];");
            assert!(
                pre.contains(&field) && pre.contains(&load),
                "{m}: prelude lacks `{field}` or `{load}`"
            );
        }
        // and the model's generated WGSL reads no parameter the table does
        // not have
        let fields: Vec<String> = m
            .info()
            .params
            .iter()
            .map(|p| hillbatch::shader::param_field_name(p.name))
            .collect();
        let text = hillbatch::trace::generated_wgsl(m);
        let mut reads = 0;
        for (ln, line) in text.lines().enumerate() {
            // `p.NAME` where `p` is an identifier of its own (not `inp.`)
            for (i, _) in line.match_indices("p.") {
                let before = line[..i].chars().next_back();
                if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '.') {
                    continue;
                }
                let name: String = line[i + 2..]
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                reads += 1;
                assert!(
                    fields.contains(&name),
                    "{m}: WGSL line {} reads unknown parameter `p.{name}`",
                    ln + 1
                );
            }
        }
        assert!(reads > 0, "{m}: the generated WGSL reads no parameter");
    }
}

/// The gunther2012-chain shader (its own module, not a `ModelId`) parses
/// and validates, has one entry point and the `WG_SIZE` override, its
/// `Config` matches `ChainGpuConfig`, and it has every function of its
/// Rust twin (`src/chain/mod.rs`).
#[test]
fn chain_module_validates_and_mirrors_rust() {
    let src = hillbatch::chain::gpu::module_source();
    let module = naga::front::wgsl::parse_str(&src)
        .unwrap_or_else(|e| panic!("chain: WGSL parse error:\n{}", e.emit_to_string(&src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("chain: WGSL validation error:\n{}", e.emit_to_string(&src)));
    assert_eq!(module.entry_points.len(), 1);
    assert!(module
        .overrides
        .iter()
        .any(|(_, o)| o.name.as_deref() == Some("WG_SIZE")));
    let span = module
        .types
        .iter()
        .find_map(|(_, t)| match (&t.name, &t.inner) {
            (Some(n), naga::TypeInner::Struct { span, .. }) if n == "Config" => Some(*span),
            _ => None,
        })
        .expect("struct Config");
    assert_eq!(
        span as usize,
        size_of::<hillbatch::chain::gpu::ChainGpuConfig>()
    );
    let rust = include_str!("../../src/chain/mod.rs");
    let wgsl_fns: BTreeSet<String> = module
        .functions
        .iter()
        .filter_map(|(_, f)| f.name.clone())
        .filter(|n| n.starts_with("chain_"))
        .collect();
    let rust_fns: BTreeSet<String> = rust
        .lines()
        .filter_map(|l| l.trim_start().strip_prefix("pub fn chain_"))
        .map(|l| format!("chain_{}", l.split(['<', '(']).next().unwrap()))
        .collect();
    assert_eq!(wgsl_fns, rust_fns, "chain functions: WGSL vs Rust");
}

/// The members (name, offset) and size of WGSL struct `name` in `module`.
fn wgsl_struct(module: &naga::Module, name: &str) -> (Vec<(String, usize)>, usize) {
    module
        .types
        .iter()
        .find_map(|(_, t)| match (&t.name, &t.inner) {
            (Some(n), naga::TypeInner::Struct { members, span }) if n == name => Some((
                members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
                    .collect(),
                *span as usize,
            )),
            _ => None,
        })
        .unwrap_or_else(|| panic!("struct {name}"))
}

/// The GPU layouts declared once in Rust and emitted into the WGSL
/// preludes: each uniform block's WGSL members sit at the Rust offsets with
/// the Rust size; the summary words' WGSL constants are the Rust offsets,
/// contiguous and `SUMMARY_WORDS` in all; `struct Load` has the fields of
/// `PackedLoad` in order and `load_load` reads field `w` from word `w`; and
/// no shader file writes a layout or a binding of its own.
#[test]
fn gpu_layouts_are_declared_once() {
    use hillbatch::backend::gpu::GpuConfig;
    use hillbatch::chain::gpu::ChainGpuConfig;
    let driver = parse(ModelId::Martins1998);
    let chain_src = hillbatch::chain::gpu::module_source();
    let chain = naga::front::wgsl::parse_str(&chain_src).expect("chain module parses");
    for (what, module, rust, size) in [
        (
            "GpuConfig",
            &driver,
            GpuConfig::wgsl_offsets(),
            size_of::<GpuConfig>(),
        ),
        (
            "ChainGpuConfig",
            &chain,
            ChainGpuConfig::wgsl_offsets(),
            size_of::<ChainGpuConfig>(),
        ),
    ] {
        let (members, span) = wgsl_struct(module, "Config");
        assert_eq!(span, size, "{what}: WGSL size {span} vs Rust {size}");
        let rust: Vec<(String, usize)> = rust.iter().map(|(n, o)| (n.to_string(), *o)).collect();
        assert_eq!(members, rust, "{what}: WGSL (member, offset) vs Rust");
    }
    // summary words: WGSL constants equal the Rust offsets, which tile 0..SUMMARY_WORDS
    let words = hillbatch::shader::summary::WORDS;
    let mut next = 0;
    let prelude = hillbatch::shader::prelude(ModelId::Martins1998);
    for (name, off, width) in words {
        assert_eq!(*off, next, "summary word {name} follows the previous one");
        next += width;
        let c = format!("const SUM_{name}: u32 = {off}u;");
        assert!(prelude.contains(&c), "prelude lacks `{c}`");
    }
    assert_eq!(
        next,
        hillbatch::shader::SUMMARY_WORDS,
        "summary words in all"
    );
    // the load: struct Load in PackedLoad's field order, word w -> field w
    let (members, _) = wgsl_struct(&driver, "Load");
    let names: Vec<&str> = members.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, hillbatch::plan::LOAD_FIELDS, "struct Load fields");
    assert_eq!(hillbatch::plan::LOAD_WORDS, names.len());
    let sample = hillbatch::plan::PackedLoad {
        mass: 0.0,
        x0: 1.0,
        v0: 2.0,
        force: 3.0,
        force_after: 4.0,
        t_step: 5.0,
        gravity: 6.0,
        stiffness: 7.0,
        rest: 8.0,
        damping: 9.0,
    };
    for (w, (f, v)) in names.iter().zip(sample.words()).enumerate() {
        assert_eq!(v, w as f64, "PackedLoad::words puts `{f}` at word {w}");
        let line = format!("ld.{f} = bitcast<f32>(paths[base + {w}u * stride + idx]);");
        assert!(prelude.contains(&line), "load_load lacks `{line}`");
    }
    // no shader file declares a layout or binding of its own
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    for f in std::fs::read_dir(&root).unwrap() {
        let p = f.unwrap().path();
        let src = std::fs::read_to_string(&p).unwrap();
        for banned in [
            "@binding(",
            "struct Config",
            "struct Load ",
            "struct ObjConfig",
            "struct ReduceCfg",
        ] {
            assert!(
                !src.contains(banned),
                "{}: `{banned}` belongs in the Rust declarations",
                p.display()
            );
        }
    }
}

/// One source per model: no hand-written shader (`shaders/`) defines or
/// calls a function of a model's Rust file (each model's WGSL is generated
/// from it, `hillbatch::trace`), and `shaders/` holds no file named after
/// a model.
#[test]
fn no_hand_written_shader_holds_a_model_function() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let shaders: Vec<(String, String)> = std::fs::read_dir(root.join("shaders"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "wgsl"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    assert!(shaders.len() >= 5, "shaders/: {shaders:?}");
    let mut rust_files: Vec<String> = ModelId::ALL
        .iter()
        .map(|m| m.rust_file().to_string())
        .collect();
    rust_files.push("src/models/lifemod_common.rs".into());
    let mut checked = 0;
    for f in &rust_files {
        let stem = std::path::Path::new(f)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        assert!(
            !shaders.iter().any(|(n, _)| n == &format!("{stem}.wgsl")),
            "shaders/{stem}.wgsl: a hand-written model file"
        );
        let rust = std::fs::read_to_string(root.join(f)).unwrap();
        for name in fn_names(&rust, "") {
            // the Model trait's methods are every model's (and the driver's
            // entry points have their own `model_` names)
            if name.len() < 6 || !name.contains('_') {
                continue;
            }
            checked += 1;
            for (file, text) in &shaders {
                let hit = text.match_indices(name.as_str()).any(|(i, _)| {
                    let before = text[..i].chars().next_back();
                    let after = text[i + name.len()..].chars().next();
                    let ident =
                        |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
                    !ident(before) && !ident(after)
                });
                assert!(!hit, "shaders/{file} names `{name}` of {f}");
            }
        }
    }
    assert!(checked > 100, "only {checked} model functions found");
}
