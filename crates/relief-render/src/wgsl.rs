//! The surface shader's WGSL modules and the one step that joins them.
//!
//! WGSL has no imports (the W3C spec leaves modules to the host), so the surface shader is kept
//! as files by concern under `src/mesh/`, each naming what it uses on a line
//! `// #import NAME NAME ...`. [`compose`] joins a module with everything it imports, each once,
//! dependencies first: WGSL resolves module-scope names in any order, so the joined text is a
//! plain WGSL module, and the line numbers of an error name the module it falls in. A CPU test
//! validates every module joined with its imports alone, so each is readable and checked alone.

use std::sync::OnceLock;

/// One WGSL file of a shader made of modules.
#[derive(Clone, Copy, Debug)]
pub struct WgslModule {
    /// The name other modules import it by (its file name without `.wgsl`).
    pub name: &'static str,
    /// The file's text.
    pub source: &'static str,
}

macro_rules! mesh_modules {
    ($($name:literal),+ $(,)?) => {
        &[$(WgslModule { name: $name, source: include_str!(concat!("mesh/", $name, ".wgsl")) }),+]
    };
}

/// The surface shader's modules (`src/mesh/*.wgsl`), from the bottom up.
pub const MESH_MODULES: &[WgslModule] = mesh_modules![
    "bindings",
    "vertex",
    "height_field",
    "exact",
    "parallax",
    "shadows",
    "ao",
    "object_shadows",
    "lighting",
    "triplanar",
    "surface",
];

/// The module of [`MESH_MODULES`] whose composition is the surface shader.
pub const MESH_ROOT: &str = "surface";

/// The names on a module's `// #import` lines, in order.
pub fn imports(source: &str) -> Vec<&str> {
    source
        .lines()
        .filter_map(|l| l.trim().strip_prefix("// #import "))
        .flat_map(str::split_whitespace)
        .collect()
}

/// `root` joined with every module it imports, directly or not: each once, a module after
/// everything it imports. An import that names no module of `modules`, or a loop of imports,
/// is an error naming the modules.
pub fn compose(modules: &[WgslModule], root: &str) -> Result<String, String> {
    fn visit<'m>(
        modules: &'m [WgslModule],
        name: &str,
        path: &mut Vec<&'m str>,
        done: &mut Vec<&'m str>,
        out: &mut String,
    ) -> Result<(), String> {
        let module = modules
            .iter()
            .find(|m| m.name == name)
            .ok_or_else(|| match path.last() {
                Some(by) => format!("WGSL module `{by}` imports `{name}`, which does not exist"),
                None => format!("no WGSL module `{name}`"),
            })?;
        if done.contains(&module.name) {
            return Ok(());
        }
        if path.contains(&module.name) {
            return Err(format!(
                "WGSL imports loop: {} -> {name}",
                path.join(" -> ")
            ));
        }
        path.push(module.name);
        for i in imports(module.source) {
            visit(modules, i, path, done, out)?;
        }
        path.pop();
        done.push(module.name);
        out.push_str(&format!("// ---- module {} ----\n", module.name));
        out.push_str(module.source);
        if !module.source.ends_with('\n') {
            out.push('\n');
        }
        Ok(())
    }
    let mut out = String::new();
    visit(modules, root, &mut Vec::new(), &mut Vec::new(), &mut out)?;
    Ok(out)
}

/// The WGSL source of the surface shader: [`MESH_ROOT`] composed from [`MESH_MODULES`].
pub fn mesh_wgsl() -> &'static str {
    static MESH: OnceLock<String> = OnceLock::new();
    MESH.get_or_init(|| compose(MESH_MODULES, MESH_ROOT).expect("the surface shader's modules"))
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: WgslModule = WgslModule {
        name: "a",
        source: "const A: u32 = 1u;\n",
    };
    const B: WgslModule = WgslModule {
        name: "b",
        source: "// #import a\nconst B: u32 = A;\n",
    };
    const C: WgslModule = WgslModule {
        name: "c",
        source: "// #import a b\nconst C: u32 = B + A;",
    };

    #[test]
    fn a_module_comes_once_after_what_it_imports() {
        let s = compose(&[C, B, A], "c").unwrap();
        let at = |x: &str| s.find(x).unwrap();
        assert!(at("const A") < at("const B") && at("const B") < at("const C"));
        assert_eq!(s.matches("const A").count(), 1);
        assert!(s.ends_with("A;\n"));
        assert_eq!(compose(&[A], "a").unwrap().matches("module a").count(), 1);
    }

    #[test]
    fn unknown_imports_and_loops_are_named() {
        let e = compose(&[B], "b").unwrap_err();
        assert!(e.contains("`b` imports `a`"), "{e}");
        let x = WgslModule {
            name: "x",
            source: "// #import y\n",
        };
        let y = WgslModule {
            name: "y",
            source: "// #import x\n",
        };
        let e = compose(&[x, y], "x").unwrap_err();
        assert!(e.contains("x -> y -> x"), "{e}");
    }
}
