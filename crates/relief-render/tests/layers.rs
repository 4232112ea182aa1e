//! The crate's modules depend on each other one way: the crate's doc (`lib.rs`) lists them from
//! the bottom up, and each module's code (comments aside) names only modules listed before it.
//! A loop (the renderer reading back through the offscreen target that owns a renderer, say)
//! fails here, and so does a module the list leaves out.

use std::collections::HashMap;
use std::path::Path;

/// The modules the crate's doc lists after "from the bottom up", in order, and the `pub mod`
/// lines of lib.rs (in rustfmt's order).
fn module_order(src: &Path) -> (Vec<String>, Vec<String>) {
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let doc: String = lib
        .lines()
        .filter_map(|l| l.strip_prefix("//!"))
        .skip_while(|l| !l.contains("from the bottom up"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .collect();
    let listed = doc
        .split(',')
        .map(|m| {
            // `[`name`](target)` where the name alone is ambiguous (`env`, also a macro).
            let m = m.trim().trim_end_matches('.');
            m.split("](")
                .next()
                .unwrap_or(m)
                .trim_matches(|c| "[`]".contains(c))
        })
        .map(str::to_string)
        .collect();
    let declared = lib
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|m| m.trim_end_matches(';').to_string())
        .collect();
    (listed, declared)
}

/// The modules `code` names as `crate::NAME`, outside comments.
fn uses(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in code.lines() {
        let line = line.split("//").next().unwrap_or("");
        let mut rest = line;
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + "crate::".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            // `crate::Type` (a re-export at the root) is not a module.
            if name.chars().next().is_some_and(|c| c.is_ascii_lowercase()) {
                out.push(name);
            }
        }
    }
    out
}

#[test]
fn modules_depend_on_each_other_one_way() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let (order, declared) = module_order(&src);
    assert!(order.len() > 5, "lib.rs lists {order:?}");
    let (mut a, mut b) = (order.clone(), declared);
    a.sort();
    b.sort();
    assert_eq!(
        a, b,
        "the crate doc's list of modules against lib.rs's `pub mod` lines"
    );
    let rank: HashMap<&str, usize> = order
        .iter()
        .enumerate()
        .map(|(i, m)| (m.as_str(), i))
        .collect();
    let mut wrong = Vec::new();
    for (i, module) in order.iter().enumerate() {
        let code = std::fs::read_to_string(src.join(format!("{module}.rs"))).unwrap();
        for used in uses(&code) {
            match rank.get(used.as_str()) {
                Some(&j) if j < i => {}
                Some(_) => wrong.push(format!("{module} uses {used}, listed after it")),
                None => wrong.push(format!("{module} uses crate::{used}, not a listed module")),
            }
        }
    }
    wrong.sort();
    wrong.dedup();
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn the_check_sees_a_use_and_skips_comments() {
    let code = "use crate::gpu::Gpu;\n/// [`crate::scene`] in a doc\nlet x = crate::Renderer::new(); // crate::mips\n";
    assert_eq!(uses(code), vec!["gpu".to_string()]);
}
