//! `relief bench`: its table, JSON and heatmaps.

use super::*;

#[test]
fn bench_writes_table_json_and_heatmaps() {
    let dir = Dir::new("bench");
    // One small scene, one frame: what every run below shares.
    let bench = |more: &[&str]| {
        let base = [
            "bench", "--quick", "--scenes", "steps", "--angles", "60", "--frames", "1",
        ];
        relief(&dir.0, &[&base[..], more].concat())
    };
    let o = bench(&[
        "--techniques",
        "pom,exact",
        "--size",
        "64x48",
        "--out",
        "b",
        "--json",
        "r.json",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("b/bench.md")).unwrap();
    assert!(
        md.contains("| steps | 60° | pom |") && md.contains("| steps | 60° | exact |"),
        "{md}"
    );
    let json = std::fs::read_to_string(dir.path("r.json")).unwrap();
    assert_eq!(json.matches("\"technique\"").count(), 2, "{json}");
    assert!(
        json.contains("\"shadows\": \"off\"") && md.contains("shadows off"),
        "{json}"
    );
    for f in ["steps-steps-60-pom.png", "error-steps-60-exact.png"] {
        assert!(dir.path("b").join(f).exists(), "{f} missing");
    }
    // The exact row's p99 error against the fields it traced is reported and tiny, with the
    // mean level traced (the level-0 error, column 9, is what those levels could not resolve).
    let exact_line = md.lines().find(|l| l.contains("| exact |")).unwrap();
    let col = |i: usize| -> f64 {
        exact_line
            .split('|')
            .nth(i)
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    };
    let (level, p99) = (col(12), col(13));
    assert!(p99 <= 0.5 && level >= 0.0, "{exact_line}");
    assert!(col(9) >= 0.0, "{exact_line}");
    assert!(json.contains("\"exact_p99_at_level\": "), "{json}");
    // The reference's cells per ray belong to the scene: the same on every technique's row, and
    // at least the one cell a ray starts in.
    let cells = |technique: &str| -> f64 {
        let line = md.lines().find(|l| l.contains(technique)).unwrap();
        line.split('|').nth(11).unwrap().trim().parse().unwrap()
    };
    assert!(cells("| exact |") >= 1.0, "{md}");
    assert_eq!(cells("| exact |"), cells("| pom |"), "{md}");
    assert!(json.contains("\"reference_cells_mean\": "), "{json}");
    // A group pays for its slowest pixel: its samples lie between the mean and the maximum (as
    // printed: the mean and the group to 0.1, the maximum to 1).
    for technique in ["| pom |", "| exact |"] {
        let line = md.lines().find(|l| l.contains(technique)).unwrap();
        let col = |i: usize| -> f64 { line.split('|').nth(i).unwrap().trim().parse().unwrap() };
        let (mean, max, group) = (col(5), col(6), col(7));
        assert!(mean - 0.05 <= group && group <= max + 0.5, "{line}");
    }
    assert!(json.contains("\"samples_group_max_mean\": "), "{json}");
    // The summary: exact's time as a multiple of POM's, from the table's two rows (one view:
    // lowest, highest and median alike), whether that is cheaper, and its worst p99 error.
    let ms = |technique: &str| -> f64 {
        let line = md.lines().find(|l| l.contains(technique)).unwrap();
        line.split('|').nth(4).unwrap().trim().parse().unwrap()
    };
    let ratio = ms("| steps | 60° | exact |") / ms("| steps | 60° | pom |");
    let line = md
        .lines()
        .find(|l| l.starts_with("| exact | — |"))
        .unwrap_or_else(|| panic!("no summary line for exact: {md}"));
    // "| exact | — | LO–HI× (median MED×) | K of 1 views | P99 |" (the table's ms are rounded
    // to 0.001, so the ratio from them may differ in its last digit).
    let cells: Vec<&str> = line.split('|').map(str::trim).collect();
    let numbers: Vec<f64> = cells[3]
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap())
        .collect();
    assert_eq!(numbers.len(), 3, "{line}");
    for x in numbers {
        assert!((x - ratio).abs() <= 0.006, "{line} (ratio {ratio})");
    }
    if (ratio - 1.0).abs() > 0.01 {
        let cheaper = if ratio < 1.0 { 1 } else { 0 };
        assert_eq!(cells[4], format!("{cheaper} of 1 views"), "{line}");
    }
    let p99_cell: f64 = cells[5].parse().unwrap();
    assert!((p99_cell - p99).abs() <= 0.001, "{line}: p99 {p99}");
    assert!(md.contains("| pom | — | — | — |"), "{md}");
    assert!(
        json.contains("\"summary\": [") && json.contains("\"of\": \"exact\""),
        "{json}"
    );
    // Without the reference the error cells are empty and the JSON says null.
    let o = bench(&[
        "--techniques",
        "exact",
        "--size",
        "32x24",
        "--out",
        "n",
        "--no-reference",
        "--shadows",
        "exact",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("n/bench.md")).unwrap();
    assert!(md.contains("shadows exact"), "{md}");
    // The error cells (and the shadow agreement) empty; the level traced is still there.
    let line = md.lines().find(|l| l.contains("| exact |")).unwrap();
    let cells: Vec<&str> = line.split('|').map(str::trim).collect();
    assert!(
        cells[8..=12].iter().all(|c| c.is_empty())
            && cells[13].parse::<f64>().is_ok()
            && cells[14].is_empty()
            && !line.contains("NaN"),
        "{line}"
    );
    let json = std::fs::read_to_string(dir.path("n/bench.json")).unwrap();
    assert!(json.contains("\"error_p99_texels\": null"), "{json}");
    assert!(json.contains("\"reference_cells_mean\": null"), "{json}");
    must_fail(&dir, &["bench", "--scenes", "moon"], &["moon"]);
    must_fail(&dir, &["bench", "--angles", "95"], &["95"]);
    // The maps' size is the user's to choose (the scenes are the built-in materials).
    let o = bench(&[
        "--techniques",
        "exact",
        "--map-size",
        "64",
        "--size",
        "32x32",
        "--out",
        "m",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("m/bench.md")).unwrap();
    let json = std::fs::read_to_string(dir.path("m/bench.json")).unwrap();
    assert!(
        md.contains("64² maps") && json.contains("\"map_size\": 64"),
        "{md}"
    );
    must_fail(&dir, &["bench", "--map-size", "8"], &["8", "16..=4096"]);
    // Refused before anything runs (it was found only when the results were written).
    must_fail(
        &dir,
        &["bench", "--json", "nowhere/b.json"],
        &["nowhere/b.json", "does not exist"],
    );
    // With shadows, a last column: how often each pixel's light visibility matches the
    // reference's; exact shadows from exact hits match it.
    let o = bench(&[
        "--techniques",
        "exact",
        "--size",
        "64x48",
        "--out",
        "s",
        "--shadows",
        "exact",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("s/bench.md")).unwrap();
    assert!(
        md.contains("| reference cells | shadow agreement |"),
        "{md}"
    );
    let line = md.lines().find(|l| l.contains("| exact |")).unwrap();
    assert!(shadow_agreement_column(line) >= 99.0, "{line}");
    let json = std::fs::read_to_string(dir.path("s/bench.json")).unwrap();
    assert!(json.contains("\"shadow_agreement\": "), "{json}");
    // With a light angle the column compares each pixel's visible share of the light.
    let o = bench(&[
        "--techniques",
        "exact",
        "--size",
        "64x48",
        "--out",
        "p",
        "--shadows",
        "exact",
        "--light-angle",
        "4",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("p/bench.md")).unwrap();
    assert!(md.contains("shadows exact with a 4° light"), "{md}");
    let line = md.lines().find(|l| l.contains("| exact |")).unwrap();
    assert!(shadow_agreement_column(line) >= 99.0, "{line}");
    let json = std::fs::read_to_string(dir.path("p/bench.json")).unwrap();
    assert!(json.contains("\"light_angle_deg\": 4,"), "{json}");
    // And one more against the disc's brute-force truth: "mean / share within", small and
    // mostly within.
    assert!(md.contains("| shadow agreement | against the disc"), "{md}");
    let disc = line.split('|').nth(13).unwrap().trim().to_string();
    let (mean, within) = disc.split_once(" / ").unwrap();
    let mean: f64 = mean.parse().unwrap();
    let within: f64 = within.trim_end_matches('%').parse().unwrap();
    assert!(mean < 0.05 && within > 80.0, "{line}");
    assert!(json.contains("\"disc_error_mean\": 0."), "{json}");
    // With ambient occlusion its horizon walks are counted with the view ray's reads.
    let samples = |out: &str| -> f64 {
        let md = std::fs::read_to_string(dir.path(&format!("{out}/bench.md"))).unwrap();
        let line = md
            .lines()
            .find(|l| l.contains("| exact |"))
            .unwrap()
            .to_string();
        line.split('|').nth(5).unwrap().trim().parse().unwrap()
    };
    let o = bench(&[
        "--techniques",
        "exact",
        "--size",
        "64x48",
        "--out",
        "a",
        "--no-reference",
        "--ao",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("a/bench.md")).unwrap();
    assert!(md.contains("ambient occlusion within 0.05 UV"), "{md}");
    let json = std::fs::read_to_string(dir.path("a/bench.json")).unwrap();
    assert!(json.contains("\"ao_radius\": 0.05,"), "{json}");
    assert!(
        samples("a") > samples("b") + 8.0,
        "{} against {}",
        samples("a"),
        samples("b")
    );
    // Baked, it makes no walks per pixel: the view ray's reads alone.
    let o = bench(&[
        "--techniques",
        "exact",
        "--size",
        "64x48",
        "--out",
        "k",
        "--no-reference",
        "--ao",
        "--ao-mode",
        "baked",
        "--brdf",
        "ggx",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("k/bench.md")).unwrap();
    assert!(md.contains("0.05 UV, baked once per map"), "{md}");
    assert!(md.contains("BRDF ggx"), "{md}");
    let json = std::fs::read_to_string(dir.path("k/bench.json")).unwrap();
    assert!(json.contains("\"ao_baked\": true,"), "{json}");
    assert!(json.contains("\"brdf\": \"ggx\","), "{json}");
    assert_eq!(samples("k"), samples("b"));
    must_fail(&dir, &["bench", "--shadows", "hard"], &["hard"]);
    must_fail(
        &dir,
        &["bench", "--penumbra-planes", "9"],
        &["penumbra planes", "9"],
    );
    // On wgpu's GL backend, which cannot render into RGBA32F: hit errors are refused up front
    // (naming the way out), and timings with samples work, read from a half-float target.
    must_fail(
        &dir,
        &["bench", "--backend", "gl"],
        &["Rgba32Float", "--no-reference"],
    );
    let o = bench(&[
        "--backend",
        "gl",
        "--techniques",
        "pom,exact",
        "--size",
        "64x48",
        "--out",
        "gl",
        "--no-reference",
    ]);
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("gl/bench.md")).unwrap();
    assert!(md.contains("backend Gl"), "{md}");
    for technique in ["| pom |", "| exact |"] {
        let line = md.lines().find(|l| l.contains(technique)).unwrap();
        let samples: f64 = line.split('|').nth(5).unwrap().trim().parse().unwrap();
        assert!(samples >= 1.0, "{line}");
    }
}

/// The last column of a bench table row with shadows, in percent.
fn shadow_agreement_column(line: &str) -> f64 {
    line.split('|')
        .nth(12)
        .unwrap()
        .trim()
        .trim_end_matches('%')
        .parse()
        .unwrap()
}

#[test]
fn bench_scaling_reports_cost_against_map_size() {
    // Every scene at 256², 1024² and 4096², then a table of each technique's median time per
    // size and the 4096² one's ratio to 1024²'s, from the rows above it.
    let dir = Dir::new("bench-scaling");
    let o = relief(
        &dir.0,
        &[
            "bench",
            "--scaling",
            "--scenes",
            "bricks",
            "--angles",
            "60",
            "--frames",
            "1",
            "--size",
            "32x24",
            "--techniques",
            "exact",
            "--no-reference",
            "--out",
            "s",
        ],
    );
    assert!(o.status.success(), "{}", error_line(&o));
    let md = std::fs::read_to_string(dir.path("s/bench.md")).unwrap();
    let ms = |scene: &str| -> f64 {
        let line = md
            .lines()
            .find(|l| l.starts_with(&format!("| {scene} | 60° | exact |")));
        let line = line.unwrap_or_else(|| panic!("no row for {scene}: {md}"));
        line.split('|').nth(4).unwrap().trim().parse().unwrap()
    };
    let (a, b, c) = (ms("bricks@256"), ms("bricks@1024"), ms("bricks@4096"));
    let line = md
        .lines()
        .find(|l| l.starts_with("| bricks | exact |"))
        .unwrap_or_else(|| panic!("no scaling row: {md}"));
    let cells: Vec<f64> = line
        .split('|')
        .skip(3)
        .filter_map(|c| c.trim().trim_end_matches('×').parse().ok())
        .collect();
    assert_eq!(cells.len(), 4, "{line}");
    for (got, want) in cells.iter().zip([a, b, c, c / b]) {
        assert!((got - want).abs() <= 0.006 + 0.005 * want, "{line}: {want}");
    }
    assert!(md.contains("256², 1024² and 4096² maps"), "{md}");
    must_fail(
        &dir,
        &["bench", "--scaling", "--map-size", "64"],
        &["--map-size"],
    );
}
