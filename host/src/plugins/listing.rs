//! A registry as text, for `navlab plugins` and the start of a run.

use std::fmt;

use super::registry::Registry;

/// The registry as text: components, then shadowed components, then load failures.
pub fn listing(reg: &Registry) -> String {
    use fmt::Write;
    let mut out = String::new();
    let rows: Vec<[String; 5]> = reg
        .components
        .values()
        .map(|e| {
            let lib = &reg.libraries[e.library];
            [
                e.info.name.to_string(),
                e.info.role.name().to_string(),
                lib.manifest.version.to_string(),
                lib.path.display().to_string(),
                e.info.description.to_string(),
            ]
        })
        .collect();
    let _ = writeln!(
        out,
        "Components ({} from {} libraries):",
        rows.len(),
        reg.libraries.len()
    );
    if rows.is_empty() {
        let _ = writeln!(
            out,
            "  none (are the plugins built? `cargo build --workspace`, or pass --plugin-dir)"
        );
    } else {
        let header = [
            "name".to_string(),
            "role".into(),
            "version".into(),
            "library".into(),
            "description".into(),
        ];
        let mut widths = [0usize; 4];
        for r in std::iter::once(&header).chain(&rows) {
            for (w, cell) in widths.iter_mut().zip(r.iter()) {
                *w = (*w).max(cell.chars().count());
            }
        }
        for r in std::iter::once(&header).chain(&rows) {
            let _ = writeln!(
                out,
                "  {:<w0$}  {:<w1$}  {:<w2$}  {:<w3$}  {}",
                r[0],
                r[1],
                r[2],
                r[3],
                r[4],
                w0 = widths[0],
                w1 = widths[1],
                w2 = widths[2],
                w3 = widths[3],
            );
        }
    }
    let _ = writeln!(out, "\nShadowed components ({}):", reg.shadowed.len());
    if reg.shadowed.is_empty() {
        let _ = writeln!(out, "  none");
    }
    for s in &reg.shadowed {
        let _ = writeln!(
            out,
            "  {} `{}` in {} is hidden by the one in {}",
            s.role.name(),
            s.name,
            s.path.display(),
            s.by.display()
        );
    }
    let _ = writeln!(out, "\nLoad failures ({}):", reg.failures.len());
    if reg.failures.is_empty() {
        let _ = writeln!(out, "  none");
    }
    for f in &reg.failures {
        let _ = writeln!(out, "  {f}");
    }
    out
}

/// One component's card for `navlab plugins show NAME`: role, library, version,
/// description, and each parameter with its TOML type, default and doc. `None`
/// when no component has that name (any role).
pub fn component_card(reg: &Registry, name: &str) -> Option<String> {
    use fmt::Write;
    let mut out = String::new();
    for e in reg
        .components
        .values()
        .filter(|e| e.info.name.as_str() == name)
    {
        let lib = &reg.libraries[e.library];
        let _ = writeln!(
            out,
            "{} ({}) — {}\n  library: {} {} ({})",
            e.info.name,
            e.info.role.name(),
            e.info.description,
            lib.manifest.name,
            lib.manifest.version,
            lib.path.display()
        );
        if e.info.params.is_empty() {
            let _ = writeln!(out, "  parameters: none");
            continue;
        }
        let _ = writeln!(
            out,
            "  parameters (set in an experiment as `params: #{{ {}: #{{ key: value }} }}`):",
            e.info.name
        );
        let rows: Vec<[String; 3]> = e
            .info
            .params
            .iter()
            .map(|p| {
                [
                    p.name.to_string(),
                    p.kind.to_string(),
                    format!("default {}", p.default),
                ]
            })
            .collect();
        let mut w = [0usize; 3];
        for r in &rows {
            for (wi, c) in w.iter_mut().zip(r) {
                *wi = (*wi).max(c.chars().count());
            }
        }
        for (r, p) in rows.iter().zip(e.info.params.iter()) {
            let _ = writeln!(
                out,
                "    {:<w0$}  {:<w1$}  {:<w2$}  {}",
                r[0],
                r[1],
                r[2],
                p.doc,
                w0 = w[0],
                w1 = w[1],
                w2 = w[2]
            );
        }
    }
    (!out.is_empty()).then_some(out)
}
