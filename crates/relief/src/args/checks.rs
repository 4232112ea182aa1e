//! Notes and warnings about what the options and maps make of each other, and the checks that
//! keep an output from overwriting an input.

use super::*;
use anyhow::{bail, Result};
use relief_core::{Material, NormalY};
use relief_render::{Shadows, Technique};
use std::path::{Path, PathBuf};

/// What a light angle (`--light-angle`, or a light's `~DEG`) does not do under `shadows`: it
/// only shapes exact shadows and, where objects cast them (`object_shadows`), object shadows.
pub fn light_angle_note(
    light_angle: f32,
    lights: &[LightSpec],
    shadows: Shadows,
    object_shadows: bool,
) -> Option<String> {
    if shadows == Shadows::Exact || object_shadows {
        return None;
    }
    let what = if light_angle > 0.0 {
        format!("--light-angle {light_angle}")
    } else {
        let sized = lights.iter().find(|l| l.has_size())?;
        match sized.0.radius {
            Some(r) => format!("a light's ~r{r}"),
            None => format!("a light's ~{}", sized.0.angle.unwrap_or(0.0)),
        }
    };
    Some(format!(
        "{what} has no effect under --shadows {}: only exact shadows, and the shadows of --add \
         objects, have penumbrae from it",
        shadows.name()
    ))
}

/// A note when a parallax technique has no relief to trace: the height map is flat (none was
/// given or found, as with glTF materials or a lone normal map), so it draws plain normal
/// mapping.
pub fn no_relief_note(material: &Material, technique: Technique) -> Option<String> {
    let flat = material.height.data.windows(2).all(|w| w[0] == w[1]);
    (technique.uses_height() && flat).then(|| {
        format!(
            "material {} has a flat height map (none was given, or it is constant), so --technique \
             {technique} draws no parallax; give --height, or derive one from the normal map with \
             `relief texture height-from-normal`",
            material.name
        )
    })
}

/// A warning when a normal map file does not look like a tangent-space one
/// ([`relief_core::NormalMap::suspicion`]).
pub fn normal_map_warning(material: &Material) -> Option<String> {
    let s = &material.sources;
    let name = match (&s.normal, &s.normal_label) {
        (Some(p), _) => p.display().to_string(),
        (None, Some(label)) => label.clone(),
        (None, None) => return None,
    };
    Some(format!("{name}: {}", material.normal.suspicion()?))
}

/// Each map of `material` that does not tile ([`relief_core::tiling`]), named, with how its
/// seams step: what `--uv-scale` (or the viewer's tiling) would show as lines. Maps without a
/// file of their own (built-in, derived, a glTF's embedded ones) are left out (a normal map
/// derived from a height map that does not tile has the height map's seam, named).
pub fn seam_warnings(material: &Material) -> Vec<String> {
    use relief_core::tiling;
    let s = &material.sources;
    let mut out = Vec::new();
    let mut check =
        |file: &Option<PathBuf>, what: &str, seams: &dyn Fn() -> tiling::Seams, floor| {
            if let Some(p) = file {
                if let Some(d) = seams().describe(floor) {
                    out.push(format!(
                        "{what} {} does not tile ({d}): tiled, its seams show as lines",
                        p.display()
                    ));
                }
            }
        };
    check(
        &s.albedo,
        "albedo",
        &|| tiling::color_seams(&material.albedo),
        tiling::COLOR_FLOOR,
    );
    check(
        &s.normal,
        "normal map",
        &|| tiling::normal_seams(&material.normal),
        tiling::NORMAL_FLOOR,
    );
    if !s.height_in_normal_alpha {
        check(
            &s.height,
            "height map",
            &|| tiling::height_seams(&material.height),
            tiling::HEIGHT_FLOOR,
        );
    }
    out
}

/// A note when the height map came from the normal map's alpha channel (it changes the picture,
/// so it is said without -v).
pub fn alpha_height_note(material: &Material) -> Option<String> {
    let s = &material.sources;
    let normal = s.normal.as_ref()?.display();
    if s.height_in_normal_alpha {
        return Some(format!(
            "height map: {} (an RGBA normal map with varying alpha); --height or \
             --normal-alpha ignore to not use it",
            s.height_label().unwrap_or_default()
        ));
    }
    s.alpha_not_height.as_ref().map(|c| {
        format!(
            "the alpha channel of {normal} varies but does not follow its slopes (correlation \
             {c}), so it is not taken as the height map (a gloss or mask channel?); \
             --normal-alpha height takes it anyway"
        )
    })
}

/// A material's height map against its normal map, both from files
/// ([`relief_core::consistency`]), compared once when the maps load; the notes below are read
/// from it.
#[derive(Clone, Debug)]
pub struct MapCheck {
    pub agreement: relief_core::consistency::Agreement,
    pub(super) height: String,
    pub(super) normal: String,
}

impl MapCheck {
    /// `None` unless both maps were read from files (a glTF's normal texture counts; a derived
    /// normal map agrees by construction).
    pub fn of(material: &Material) -> Option<MapCheck> {
        let s = &material.sources;
        let height = s.height_label()?;
        let normal = match &s.normal {
            Some(p) => p.display().to_string(),
            None => s.normal_label.clone()?,
        };
        Some(MapCheck {
            agreement: relief_core::consistency::compare(&material.height, &material.normal),
            height,
            normal,
        })
    }

    /// A warning when the maps disagree about the relief: a depth map given as a height map,
    /// or a normal map read with the wrong green convention. `invert_height` and `normal_y`
    /// are the settings the maps were loaded with; the advice says which to change.
    pub fn disagreement(&self, invert_height: bool, normal_y: NormalY) -> Option<String> {
        use relief_core::consistency::Finding;
        let invert = if invert_height {
            "drop --invert-height"
        } else {
            "if it is a depth map (white = deep), pass --invert-height"
        };
        let other_y = match normal_y {
            NormalY::Up => "--normal-y down (DirectX)",
            NormalY::Down => "--normal-y up (OpenGL)",
        };
        let (h, n) = (&self.height, &self.normal);
        let what = match self.agreement.finding() {
            Finding::Agree | Finding::NoEvidence => return None,
            Finding::HeightInverted => {
                format!("height map {h} looks inverted against normal map {n}; {invert}")
            }
            Finding::GreenFlipped => format!(
                "normal map {n}'s green channel disagrees with height map {h}; try {other_y}"
            ),
            Finding::HeightInvertedAndGreenFlipped => format!(
                "height map {h} looks inverted against normal map {n}, and the normal map's \
                 green channel too; {invert}, and try {other_y}"
            ),
            Finding::HeightInvertedOrGreenFlipped => format!(
                "height map {h} and normal map {n} disagree (the relief varies along one axis, \
                 so it cannot tell which is wrong); {invert}, or try {other_y}"
            ),
        };
        Some(format!(
            "{what} (slope correlation {})",
            self.agreement.describe()
        ))
    }

    /// A note when the normal map's slopes imply a height scale more than twice or less than
    /// half the one given: lighting (from the normal map) and parallax (from the height map at
    /// `height_scale`) then show the relief at different depths.
    pub fn scale_mismatch(&self, height_scale: f32) -> Option<String> {
        let implied = self.agreement.height_scale?;
        let ratio = height_scale as f64 / implied;
        if (0.5..=2.0).contains(&ratio) || height_scale <= 0.0 {
            return None;
        }
        // Mind the magnitude: scales run from 0.001 to 1.
        let digits = (2.0 - implied.log10().floor()).clamp(2.0, 6.0) as usize;
        Some(format!(
            "normal map {}'s slopes match --height-scale {implied:.digits$} for height map {} \
             (given: {height_scale}), so lighting and parallax show the relief at different \
             depths; --height-scale {implied:.digits$} makes them agree",
            self.normal, self.height
        ))
    }
}

/// Refuses an output path that names one of the inputs (never overwrite an input).
pub fn check_output_is_not_input(out: &Path, inputs: &[&Path]) -> Result<()> {
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    let out_c = canon(out);
    for i in inputs {
        if out == *i || (out_c.is_some() && out_c == canon(i)) {
            bail!(
                "output {} is also an input; refusing to overwrite it",
                out.display()
            );
        }
    }
    Ok(())
}

/// Refuses a PNG output that does not end in `.png` or that names one of the inputs.
pub fn check_png_output(out: &Path, inputs: &[&Path]) -> Result<()> {
    check_output_is_not_input(out, inputs)?;
    if out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        != Some("png".into())
    {
        bail!("output {} must end in .png", out.display());
    }
    Ok(())
}

/// Whether `out` names an OpenEXR file (`relief render`'s linear HDR output).
pub fn is_exr(out: &Path) -> bool {
    out.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
}
