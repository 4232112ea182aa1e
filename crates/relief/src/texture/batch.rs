//! Batches of the texture tools: inputs given as files, folders (their images) and globs
//! (`*` and `?` in the file name, matched in its folder, for shells that do not expand them);
//! outputs named after their inputs in `--out-dir`; a progress bar with counts and ETA on a
//! terminal (plain lines otherwise); several files at once; one file failing does not stop the
//! others, and the run ends with the list of failures (exit 2).

use anyhow::{anyhow, bail, Result};
use std::path::{Path, PathBuf};

/// The inputs and outputs of a one-map-in, one-map-out tool.
#[derive(clap::Args, Debug)]
pub struct Io {
    /// Input maps: files, folders (their images) or globs (`maps/*_height.png`)
    #[arg(required = true, value_name = "INPUT")]
    pub inputs: Vec<PathBuf>,
    /// Output file for a single input (written to a temp file, then renamed)
    #[arg(short, long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Folder to write each input's output into (made if missing)
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Print what would be written, and write nothing
    #[arg(long)]
    pub dry_run: bool,
}

/// Runs `one(input, output)` over `io`'s inputs and outputs (named by `name` in `--out-dir`),
/// PNG outputs checked first, with `--dry-run` and a batch's progress and failures.
pub fn each(
    io: &Io,
    name: impl Fn(&Path) -> String,
    one: impl Fn(&Path, &Path) -> Result<String> + Sync,
) -> Result<()> {
    let inputs = expand(&io.inputs)?;
    let outputs = outputs(&inputs, io.output.as_deref(), io.out_dir.as_deref(), name)?;
    let sources: Vec<&Path> = inputs.iter().map(|p| p.as_path()).collect();
    for o in &outputs {
        crate::args::check_png_output(o, &sources)?;
    }
    let jobs: Vec<(PathBuf, PathBuf)> = inputs.into_iter().zip(outputs).collect();
    if dry_run(io.dry_run, &jobs, |_| "PNG".into()) {
        return Ok(());
    }
    make_dir(io.out_dir.as_deref())?;
    run(&jobs, |(i, _)| i.display().to_string(), |(i, o)| one(i, o))
}

/// `NAME_role.png` for an input `NAME_other.png`: the name without one of `strip` (its own
/// role's suffix), then `_role`.
pub fn named(role: &'static str, strip: &'static [&'static str]) -> impl Fn(&Path) -> String {
    move |i| {
        let stem = i
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let lower = stem.to_ascii_lowercase();
        let base = strip
            .iter()
            .find(|s| lower.ends_with(*s))
            .map_or(stem.as_str(), |s| &stem[..stem.len() - s.len()]);
        format!("{base}_{role}.png")
    }
}

/// File extensions a batch takes from a folder or a glob.
const IMAGE_EXTENSIONS: [&str; 9] = [
    "png", "jpg", "jpeg", "tga", "tif", "tiff", "exr", "ktx2", "dds",
];

fn is_image(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// Whether `name` matches `pattern` (`*`: any run of characters, `?`: any one).
fn matches(pattern: &[char], name: &[char]) -> bool {
    match (pattern.first(), name.first()) {
        (None, None) => true,
        (Some('*'), _) => {
            matches(&pattern[1..], name) || (!name.is_empty() && matches(pattern, &name[1..]))
        }
        (Some('?'), Some(_)) => matches(&pattern[1..], &name[1..]),
        (Some(p), Some(n)) if p == n => matches(&pattern[1..], &name[1..]),
        _ => false,
    }
}

/// The files `inputs` name, in order: a file as it is, a folder's images (sorted), a glob's
/// matches (sorted). A folder or glob that names no image, or a missing file, is an error.
pub fn expand(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for input in inputs {
        let name = input.file_name().map(|n| n.to_string_lossy().into_owned());
        let glob = name.as_deref().is_some_and(|n| n.contains(['*', '?']));
        let found: Vec<PathBuf> = if glob {
            let dir = match input.parent() {
                Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                _ => PathBuf::from("."),
            };
            let pattern: Vec<char> = name.unwrap().chars().collect();
            let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
                .map_err(|e| anyhow!("{}: cannot read the folder ({e})", dir.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.is_file()
                        && p.file_name().is_some_and(|n| {
                            matches(&pattern, &n.to_string_lossy().chars().collect::<Vec<_>>())
                        })
                })
                .map(|p| {
                    if input.parent().is_some_and(|d| d.as_os_str().is_empty()) {
                        PathBuf::from(p.file_name().unwrap())
                    } else {
                        p
                    }
                })
                .collect();
            v.sort();
            v
        } else if input.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(input)
                .map_err(|e| anyhow!("{}: cannot read the folder ({e})", input.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && is_image(p))
                .collect();
            v.sort();
            v
        } else if input.exists() {
            vec![input.clone()]
        } else {
            bail!("{}: file not found", input.display());
        };
        if found.is_empty() {
            bail!("{}: names no image file", input.display());
        }
        out.extend(found);
    }
    Ok(out)
}

/// The files a batch works on at once: every core, at most 4 (each file's own work may use
/// every core too, as compress's encoder does, and each holds its maps in memory).
const MAX_WORKERS: usize = 4;

/// Runs `one` on every item (its label: the input's path), several at once, with a progress
/// bar on a terminal; `one` returns the line to print for its item (printed as each ends).
/// Failures are collected: the run goes on, and ends with an error listing them in the
/// items' order.
pub fn run<T: Sync>(
    items: &[T],
    label: impl Fn(&T) -> String + Sync,
    one: impl Fn(&T) -> Result<String> + Sync,
) -> Result<()> {
    use std::io::IsTerminal;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let bar = if std::io::stderr().is_terminal() && items.len() > 1 {
        let bar = indicatif::ProgressBar::new(items.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} files, {elapsed} elapsed, ETA {eta}  {msg}",
        ) {
            bar.set_style(style);
        }
        Some(bar)
    } else {
        None
    };
    let next = AtomicUsize::new(0);
    let failed = std::sync::Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, MAX_WORKERS)
        .min(items.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(k) else { break };
                if let Some(bar) = &bar {
                    bar.set_message(label(item));
                }
                let line = one(item);
                let text = match &line {
                    Ok(line) => line.clone(),
                    Err(e) => format!("error: {}", crate::one_line(e)),
                };
                match &bar {
                    Some(bar) => {
                        if !text.is_empty() {
                            bar.println(&text);
                        }
                        bar.inc(1);
                    }
                    None if text.is_empty() => {}
                    None if line.is_ok() => println!("{text}"),
                    None => eprintln!("{text}"),
                }
                if let Err(e) = line {
                    let mut f = failed.lock().unwrap_or_else(|e| e.into_inner());
                    f.push((k, format!("{}: {}", label(item), crate::one_line(&e))));
                }
            });
        }
    });
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let mut failed = failed.into_inner().unwrap_or_else(|e| e.into_inner());
    failed.sort();
    if !failed.is_empty() {
        bail!(
            "{} of {} files failed (the others were written): {}",
            failed.len(),
            items.len(),
            failed
                .into_iter()
                .map(|(_, f)| f)
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    Ok(())
}

/// Where an input's output goes: `-o` for a single input, else `DIR/` + `name(input)`. Two
/// inputs that would write the same name, and an output that is an input, are refused before
/// anything is written.
pub fn outputs(
    inputs: &[PathBuf],
    output: Option<&Path>,
    out_dir: Option<&Path>,
    name: impl Fn(&Path) -> String,
) -> Result<Vec<PathBuf>> {
    let outs: Vec<PathBuf> = match (output, out_dir) {
        (Some(_), Some(_)) => bail!("give -o for one input or --out-dir for several, not both"),
        (Some(o), None) if inputs.len() == 1 => vec![o.to_path_buf()],
        (Some(_), None) => bail!(
            "{} inputs and one -o: give --out-dir DIR to write each beside its name",
            inputs.len()
        ),
        (None, Some(dir)) => inputs.iter().map(|i| dir.join(name(i))).collect(),
        (None, None) => bail!("give -o OUT (one input) or --out-dir DIR"),
    };
    for (i, o) in outs.iter().enumerate() {
        if let Some(j) = outs[..i].iter().position(|p| p == o) {
            bail!(
                "{} and {} would both write {}",
                inputs[j].display(),
                inputs[i].display(),
                o.display()
            );
        }
    }
    let sources: Vec<&Path> = inputs.iter().map(|p| p.as_path()).collect();
    for o in &outs {
        crate::args::check_output_is_not_input(o, &sources)?;
    }
    Ok(outs)
}

/// With `--dry-run`: prints what each job would write (`describe` adds a note) and returns
/// true, for the caller to write nothing.
pub fn dry_run(
    on: bool,
    jobs: &[(PathBuf, PathBuf)],
    describe: impl Fn(&(PathBuf, PathBuf)) -> String,
) -> bool {
    if on {
        for job in jobs {
            println!(
                "would write {} from {} ({})",
                job.1.display(),
                job.0.display(),
                describe(job)
            );
        }
    }
    on
}

/// Makes `--out-dir`'s folder where one is given.
pub fn make_dir(dir: Option<&Path>) -> Result<()> {
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow!("{}: cannot create the folder ({e})", dir.display()))?;
    }
    Ok(())
}

/// `NAME.ext` for an input `NAME.png`.
pub fn with_extension(ext: &'static str) -> impl Fn(&Path) -> String {
    move |i| {
        format!(
            "{}.{ext}",
            i.file_stem().unwrap_or_default().to_string_lossy()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs_match_names_and_folders_give_their_images() {
        let m = |p: &str, n: &str| {
            matches(
                &p.chars().collect::<Vec<_>>(),
                &n.chars().collect::<Vec<_>>(),
            )
        };
        assert!(m("*_normal.png", "wall_normal.png"));
        assert!(m("wall_?.png", "wall_a.png"));
        assert!(!m("*_normal.png", "wall_albedo.png"));
        assert!(m("*", ""));
        let dir = std::env::temp_dir().join(format!("relief-batch-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["b_normal.png", "a_albedo.png", "notes.txt"] {
            std::fs::write(dir.join(f), b"x").unwrap();
        }
        let got = expand(std::slice::from_ref(&dir)).unwrap();
        assert_eq!(got, [dir.join("a_albedo.png"), dir.join("b_normal.png")]);
        let got = expand(&[dir.join("*_normal.png")]).unwrap();
        assert_eq!(got, [dir.join("b_normal.png")]);
        assert!(expand(&[dir.join("*.exr")]).is_err());
        assert!(expand(&[dir.join("missing.png")]).is_err());
        let outs = outputs(&got, None, Some(Path::new("out")), with_extension("ktx2")).unwrap();
        assert_eq!(outs, [PathBuf::from("out/b_normal.ktx2")]);
        let two = [dir.join("a.png"), dir.join("sub/a.png")];
        assert!(outputs(&two, None, Some(Path::new("out")), with_extension("dds")).is_err());
        assert!(outputs(&two, Some(Path::new("x.dds")), None, with_extension("dds")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
