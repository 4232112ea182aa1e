//! `relief`: render normal- and parallax-mapped surfaces headless to PNG.
// The doc comments of the clap structs are the options' `--help` text, whose value syntax
// (`X,Y,Z[:RRGGBB][@INTENSITY]`) rustdoc would read as links.
#![allow(rustdoc::broken_intra_doc_links)]

mod args;
mod bench;
mod compare;
mod render;
mod texture;
mod view;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "relief",
    version,
    about = "Normal mapping and parallax mapping renderer",
    long_about = "Normal mapping and parallax mapping renderer.\n\nWith no textures given, the \
                  built-in bricks material is used. Bad input exits with code 2."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// The most memory a load may take (e.g. 4G, 512M; default half of the machine's memory):
    /// a map, a material's maps together, a mesh file, or a render's targets and frames that
    /// would need more are refused before anything is decoded
    #[arg(long, global = true, value_name = "SIZE", value_parser = parse_memory)]
    max_memory: Option<u64>,
    /// Let a glTF's buffers and images be read from outside its folder (by default a URI that
    /// leaves it, `../x.bin` or an absolute path, is refused)
    #[arg(long, global = true)]
    allow_outside: bool,
}

/// A size in bytes: a number with an optional K, M, G or T suffix (binary units; `B`, `iB`
/// accepted after it).
fn parse_memory(s: &str) -> Result<u64, String> {
    let lower = s.trim().to_ascii_lowercase();
    let t = lower
        .strip_suffix("ib")
        .or_else(|| lower.strip_suffix('b'))
        .unwrap_or(&lower);
    let (num, shift) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => (
            &t[..i],
            match c {
                'k' => 10,
                'm' => 20,
                'g' => 30,
                't' => 40,
                _ => {
                    return Err(format!(
                        "memory size `{s}`: unknown unit `{c}` (K, M, G or T)"
                    ))
                }
            },
        ),
        _ => (t, 0),
    };
    let bytes = num
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v > 0.0)
        .map(|v| v * (1u64 << shift) as f64)
        .filter(|b| *b >= (1u64 << 20) as f64 && *b < 1e18)
        .ok_or_else(|| format!("memory size `{s}` is not a size of at least 1M (e.g. 4G, 512M)"))?;
    Ok(bytes as u64)
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a scene headless to a PNG, an EXR (-o NAME.exr) or an animated PNG (--turntable); default: the built-in bricks on a quad -> relief.png
    Render(render::RenderArgs),
    /// Time every technique on fixed scenes and measure its hit error against the CPU reference
    Bench(bench::BenchArgs),
    /// Open the interactive viewer (same scene options as render), with A/B split comparison
    View(view::ViewArgs),
    /// Texture tools, in batches: KTX2 / DDS compression (BC7, BC5, BC4), seamless tiling, detail-normal blending, channel packing, normal maps from height maps, photos and back, OpenGL <-> DirectX conversion, checks, built-in material export, ambient occlusion baking
    Texture(texture::TextureArgs),
}

/// On a headless Linux machine without `XDG_RUNTIME_DIR`, libwayland (probed by the EGL
/// platform that wgpu's GL backend initialises) prints "error: XDG_RUNTIME_DIR is invalid or not
/// set in the environment." to stderr on every run, which reads like a failure of relief's own.
/// Pointing the variable at a private, empty folder makes that probe fail quietly; a desktop
/// session always sets it, and then nothing changes.
#[cfg(target_os = "linux")]
fn quiet_wayland_probe() {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt};
    let usable = std::env::var_os("XDG_RUNTIME_DIR")
        .map(std::path::PathBuf::from)
        .is_some_and(|d| d.is_absolute() && d.is_dir());
    if usable {
        return;
    }
    let Ok(uid) = std::fs::metadata("/proc/self").map(|m| m.uid()) else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("relief-runtime-{uid}"));
    // It may exist from an earlier run; use it only if it is a folder of ours.
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    if std::fs::metadata(&dir).is_ok_and(|m| m.is_dir() && m.uid() == uid) {
        // Called first thing in main, before any thread exists (set_var is not thread-safe).
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
    }
}

#[cfg(not(target_os = "linux"))]
fn quiet_wayland_probe() {}

/// The chain of causes joined by ": ", in one line. A cause whose text the line already holds is
/// left out: errors that print their source (as `std::io::Error::other` around an image error
/// does) would otherwise repeat it, e.g. "No such file or directory" twice.
pub(crate) fn one_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if line.is_empty() {
            line = text;
        } else if !line.contains(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
    }
    line
}

/// Ctrl-C (and SIGTERM, SIGHUP): the temp files of the writes under way are removed, a line
/// says so, and the process exits with 130 (128 + SIGINT, as shells report an interrupt), so an
/// interrupted `bench`, `render --turntable` or texture tool leaves no partial file behind.
fn clean_up_on_interrupt() {
    let _ = ctrlc::set_handler(|| {
        let removed = relief_core::image_io::remove_partial_outputs(true);
        match removed {
            0 => eprintln!("interrupted"),
            n => eprintln!("interrupted: removed {n} partial output file(s)"),
        }
        std::process::exit(130);
    });
}

fn main() -> ExitCode {
    quiet_wayland_probe();
    clean_up_on_interrupt();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version: print as clap formats them, exit 0.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // Usage errors in one line (clap's first line names the option and the value, and
            // lists the accepted ones), exit code 2 like every other bad input.
            let text = e.render().to_string();
            eprintln!("{}", text.lines().next().unwrap_or("error: bad arguments"));
            return ExitCode::from(2);
        }
    };
    relief_core::gltf_file::set_allow_outside(cli.allow_outside);
    if let Some(bytes) = cli.max_memory {
        relief_core::image_io::set_memory_budget(bytes);
    }
    let result = match cli.command {
        Command::Render(a) => render::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::View(a) => view::run(a),
        Command::Texture(a) => texture::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn memory_sizes_parse_in_binary_units() {
        use super::parse_memory;
        assert_eq!(parse_memory("4G"), Ok(4 << 30));
        assert_eq!(parse_memory("512M"), Ok(512 << 20));
        assert_eq!(parse_memory("1.5GiB"), Ok(3 << 29));
        assert_eq!(parse_memory("2097152"), Ok(2 << 20));
        assert_eq!(parse_memory("8gb"), Ok(8 << 30));
        for bad in ["", "G", "-1G", "4X", "100K", "nan", "1e30"] {
            assert!(parse_memory(bad).is_err(), "{bad}");
        }
    }
}
