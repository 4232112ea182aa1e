//! The documentation against the code: `docs/cli.md` is clap's `--help` of every command, and
//! every relative link of the README and docs/ leads to a file that exists.

use super::*;

/// `relief ARGS... --help`, as a user sees it.
fn help(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_relief"))
        .args(args)
        .arg("--help")
        .output()
        .unwrap();
    assert!(o.status.success(), "{args:?} --help failed");
    String::from_utf8(o.stdout).unwrap()
}

/// The subcommands a help text lists under `Commands:` (without `help`).
fn subcommands(text: &str) -> Vec<String> {
    text.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

/// The CLI reference: every command's help, depth first.
fn cli_reference() -> String {
    fn walk(path: &mut Vec<String>, out: &mut String) {
        let args: Vec<&str> = path.iter().map(String::as_str).collect();
        let text = help(&args);
        let name = std::iter::once("relief")
            .chain(args.iter().copied())
            .collect::<Vec<_>>()
            .join(" ");
        out.push_str(&format!(
            "## `{name}`\n\n```text\n{}\n```\n\n",
            text.trim_end()
        ));
        for sub in subcommands(&text) {
            path.push(sub);
            walk(path, out);
            path.pop();
        }
    }
    let mut out = String::from(
        "# CLI reference\n\n\
         Every command's `--help`, generated from the code (clap). Do not edit: the test \
         `docs::the_cli_reference_is_the_help_of_every_command` fails when this page is stale; \
         `RELIEF_UPDATE_DOCS=1 cargo test -p relief --test cli docs::` writes it again. What the \
         options do, with pictures: [rendering](rendering.md), [techniques](techniques.md), \
         [your own assets](assets.md), [the viewer](viewer.md), [texture tools](texture-tools.md), \
         [accuracy and speed](accuracy-and-speed.md).\n\n",
    );
    walk(&mut Vec::new(), &mut out);
    out.trim_end().to_string() + "\n"
}

fn docs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs")
}

#[test]
fn the_cli_reference_is_the_help_of_every_command() {
    let want = cli_reference();
    // Render, view, bench, texture and its tools are all in it.
    for c in [
        "relief render",
        "relief view",
        "relief bench",
        "relief texture check",
    ] {
        assert!(want.contains(&format!("## `{c}`")), "{c} missing");
    }
    let path = docs_dir().join("cli.md");
    if std::env::var_os("RELIEF_UPDATE_DOCS").is_some() {
        std::fs::write(&path, &want).unwrap();
        return;
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "docs/cli.md is missing or stale: run RELIEF_UPDATE_DOCS=1 cargo test -p relief --test \
         cli docs:: and commit it"
    );
}

/// The relative link targets of a Markdown text: `](target)` without a scheme or an anchor.
fn relative_links(text: &str) -> Vec<String> {
    text.match_indices("](")
        .filter_map(|(i, _)| {
            let rest = &text[i + 2..];
            let target = &rest[..rest.find(')')?];
            let target = target.split('#').next()?.trim();
            (!target.is_empty() && !target.contains("://") && !target.starts_with("mailto:"))
                .then(|| target.to_string())
        })
        .collect()
}

#[test]
fn every_relative_link_of_the_docs_leads_to_a_file() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut pages = vec![root.join("README.md")];
    pages.extend(
        std::fs::read_dir(docs_dir())
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "md")),
    );
    assert!(pages.len() > 5, "{pages:?}");
    let mut broken = Vec::new();
    for page in &pages {
        let text = std::fs::read_to_string(page).unwrap();
        for link in relative_links(&text) {
            if !page.parent().unwrap().join(&link).exists() {
                broken.push(format!("{}: {link}", page.display()));
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn the_link_check_sees_links_and_skips_urls() {
    let t = "see [a](docs/a.md#x), ![i](images/b.png) and [w](https://x.org/y)";
    assert_eq!(relative_links(t), vec!["docs/a.md", "images/b.png"]);
}
