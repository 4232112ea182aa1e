//! Faults outside relief's inputs: an interrupt while a file is written, a disk that fills. Each
//! ends with nothing partial left and an existing output as it was.

use super::*;
use std::time::{Duration, Instant};

/// The hidden temp files (`.NAME.tmp-PID`) of [`relief_core::image_io::write_atomic`] in `dir`.
fn temp_files(dir: &Dir) -> Vec<String> {
    std::fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect()
}

#[test]
fn an_interrupt_while_writing_leaves_no_partial_file_and_keeps_the_old_output() {
    // A turntable writes its animated PNG at the end, long enough (60 frames of 640×360) to be
    // caught: Ctrl-C (SIGINT) sent the moment its temp file appears.
    let dir = Dir::new("interrupt");
    std::fs::write(dir.path("t.png"), b"an earlier render").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_relief"))
        .args([
            "render",
            "--turntable",
            "60",
            "--size",
            "640x360",
            "-o",
            "t.png",
        ])
        .current_dir(&dir.0)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while temp_files(&dir).is_empty() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the render ended before its output was seen being written"
        );
        assert!(start.elapsed() < Duration::from_secs(300), "no write began");
        std::thread::sleep(Duration::from_millis(2));
    }
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert_eq!(dir.files(), ["t.png"], "{stderr}");
    assert_eq!(
        std::fs::read(dir.path("t.png")).unwrap(),
        b"an earlier render"
    );
}

#[test]
fn a_full_disk_ends_in_an_error_naming_the_output_with_nothing_left() {
    // A 64 KiB tmpfs, mounted in a private mount namespace (`unshare`, as an unprivileged user
    // maps to root in its own user namespace), holds an earlier output; a 640×360 render (a few
    // hundred KiB of PNG) cannot fit beside it.
    if !cfg!(target_os = "linux")
        || !Command::new("unshare")
            .args(["--user", "--map-root-user", "--mount", "true"])
            .output()
            .is_ok_and(|o| o.status.success())
    {
        eprintln!("skipped: no private mount namespace here (unshare) to mount a small tmpfs in");
        return;
    }
    let dir = Dir::new("full-disk");
    let disk = dir.path("disk");
    std::fs::create_dir(&disk).unwrap();
    let script = format!(
        "mount -t tmpfs -o size=64k tmpfs '{d}' && printf 'an earlier render' > '{d}/keep.png' \
         && '{relief}' render --size 640x360 -o '{d}/keep.png'; echo \"rc=$?\"; ls -A '{d}'; \
         cat '{d}/keep.png'",
        d = disk.display(),
        relief = env!("CARGO_BIN_EXE_relief"),
    );
    let o = Command::new("unshare")
        .args(["--user", "--map-root-user", "--mount", "sh", "-c", &script])
        .current_dir(&dir.0)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = error_line(&o);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.first(), Some(&"rc=2"), "{stdout} {line}");
    assert!(
        line.contains("keep.png") && line.contains("No space left on device"),
        "{line}"
    );
    // Only the earlier output is on the disk, as it was.
    assert_eq!(lines[1..], ["keep.png", "an earlier render"], "{stdout}");
}
