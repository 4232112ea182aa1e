//! Block-compressed maps from texture files, uploaded as they are: the same picture as their
//! decoded copies (within BC's rounding), and Toksvig's input held at 1 for BC5 normals.

mod common;

use common::{gpu, TestScene};
use relief_core::material::MaterialFiles;
use relief_core::texfile::{self, Codec, Container, MapKind};
use relief_core::{Material, Mesh, NormalY};
use relief_render::GpuMaterial;
use std::path::{Path, PathBuf};

/// The dunes' albedo and normal map as BC7 / BC5 KTX2 files, and as PNGs of the very texels
/// those files decode to (so the two materials differ only in how they reach the GPU).
fn files(dir: &Path) -> ([PathBuf; 2], [PathBuf; 2]) {
    let m = relief_core::procedural::Builtin::Dunes.material(128, 0.05);
    let normal = image::DynamicImage::ImageRgba8(
        image::RgbaImage::from_raw(128, 128, m.normal.encode_rgba8(NormalY::Up)).unwrap(),
    );
    let albedo = image::DynamicImage::ImageRgba8(m.albedo.clone());
    let y = (NormalY::Up, NormalY::Up);
    let mut ktx = Vec::new();
    let mut png = Vec::new();
    for (name, img, kind, codec) in [
        ("d_albedo", &albedo, MapKind::Albedo, Codec::Bc7),
        ("d_normal", &normal, MapKind::Normal, Codec::Bc5),
    ] {
        let (t, _) = texfile::encode(img, kind, codec, true, y, Path::new(name)).unwrap();
        let k = dir.join(format!("{name}.ktx2"));
        std::fs::write(&k, texfile::write(&t, Container::Ktx2, None).unwrap()).unwrap();
        let p = dir.join(format!("{name}.png"));
        t.to_image().save(&p).unwrap();
        ktx.push(k);
        png.push(p);
    }
    (ktx.try_into().unwrap(), png.try_into().unwrap())
}

fn material([albedo, normal]: &[PathBuf; 2]) -> Material {
    Material::from_files(
        &MaterialFiles {
            albedo: Some(albedo),
            normal: Some(normal),
            ..MaterialFiles::default()
        },
        0.05,
    )
    .unwrap()
}

#[test]
fn bc_maps_upload_as_they_are_and_draw_as_their_decoded_copies() {
    let g = gpu();
    let dir = std::env::temp_dir().join(format!("relief-native-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (ktx, png) = files(&dir);
    let (native, decoded) = (material(&ktx), material(&png));
    assert!(native.native.albedo.is_some() && native.native.normal.is_some());
    assert!(decoded.native.albedo.is_none());
    let gm = GpuMaterial::new(g, &native).unwrap();
    if !g.has_bc() {
        eprintln!("skipped: this adapter samples no BC formats");
        return;
    }
    assert_eq!(gm.native, ["albedo bc7", "normal map bc5"]);
    assert!(gm.normal_rg);
    // A BC7 + BC5 material takes a quarter of the RGBA8 + RGBA16F textures' memory, or less.
    let (a, b) = (
        gm.textures.bytes(),
        GpuMaterial::new(g, &decoded).unwrap().textures.bytes(),
    );
    assert!(a * 3 < b, "{a} vs {b}");
    // The same picture: the GPU's filtering of the blocks against its filtering of the decoded
    // texels (level 0 up close, the file's own mips further off), Z rebuilt in the shader.
    let scene = |m: &Material| {
        let mut s = TestScene::new(Mesh::quad(), m.clone());
        s.size = (160, 96);
        s.render()
    };
    let (n, d) = (scene(&native), scene(&decoded));
    let (max, mean) = n.diff(&d);
    assert!(mean < 0.6 && max <= 12, "max {max}, mean {mean}");
    assert!(n.flip_mean(&d) < 0.02, "{}", n.flip_mean(&d));
    // A normal map read as DirectX, or flipped, is decoded: the file's levels hold the other Y.
    let mut flipped = native.clone();
    flipped.flip_normal_y();
    let gf = GpuMaterial::new(g, &flipped).unwrap();
    assert_eq!(gf.native, ["albedo bc7"]);
    std::fs::remove_dir_all(&dir).unwrap();
}
