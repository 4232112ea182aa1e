//! Encoded maps decoded by the independent decoder and compared with their sources; the
//! containers' fields read back byte by byte against the KTX 2.0 and DDS layouts.

use super::*;
use crate::procedural::Builtin;

fn none() -> &'static Path {
    Path::new("test")
}

/// `img` encoded as `kind` with `codec`, its whole chain, Y up in and out.
fn enc(img: &DynamicImage, kind: MapKind, codec: Codec) -> Result<(Texture, Quality)> {
    encode(img, kind, codec, true, (NormalY::Up, NormalY::Up), none())
}

fn builtin(b: Builtin, size: u32) -> crate::Material {
    b.material(size, 0.1)
}

/// A normal map as an 8-bit RGB image, Y up.
fn normal_image(n: &NormalMap) -> DynamicImage {
    let rgb: Vec<u8> = n
        .texels
        .iter()
        .flat_map(|&t| encode_texel(t, NormalY::Up).map(|c| (c * 255.0).round() as u8))
        .collect();
    DynamicImage::ImageRgb8(image::ImageBuffer::from_raw(n.width, n.height, rgb).unwrap())
}

fn max_diff(a: &[u8], b: &[u8], stride: usize, used: usize) -> u8 {
    a.chunks_exact(stride)
        .zip(b.chunks_exact(stride))
        .flat_map(|(x, y)| (0..used).map(move |c| x[c].abs_diff(y[c])))
        .max()
        .unwrap_or(0)
}

#[test]
fn bc5_normals_decode_within_two_levels_and_mip_one_is_the_renormalised_mean() {
    // The dunes at 256²: smooth normals, as BC5's bound assumes (a block spans a small range;
    // at 128² the same relief has 68 texels 3/255 off, and white noise has texels 18/255 off,
    // the most 8 steps between a block's two endpoints can).
    let m = builtin(Builtin::Dunes, 256);
    let img = normal_image(&m.normal);
    let (t, q) = enc(&img, MapKind::Normal, Codec::Bc5).unwrap();
    assert_eq!(t.levels.len(), 9);
    let source: Vec<u8> = img.to_rgb8().pixels().flat_map(|p| [p[0], p[1]]).collect();
    let level0 = t.decode_level(0);
    let worst = max_diff(&source, &level0, 2, 2);
    assert!(worst <= 2, "level 0 off by {worst}/255");
    // Level 1 against relief's own rule: the mean of level 0's unit normals, renormalised.
    let chain = crate::mip::normal_chain(&m.normal.texels, 256, 256);
    let want: Vec<u8> = chain[1]
        .0
        .iter()
        .flat_map(|&n| {
            let [x, y, _] = encode_texel(n, NormalY::Up);
            [x, y].map(|c| (c * 255.0).round() as u8)
        })
        .collect();
    let worst = max_diff(&want, &t.decode_level(1), 2, 2);
    assert!(worst <= 4, "level 1 off by {worst}/255");
    assert!(q.mean_angle.unwrap() < 1.0, "{q:?}");
    assert!(q.psnr > 40.0, "{q:?}");
}

#[test]
fn bc7_albedo_keeps_its_colour_and_its_mips_average_in_linear_light() {
    let m = builtin(Builtin::Bricks, 64);
    let img = DynamicImage::ImageRgba8(m.albedo.clone());
    let (t, q) = enc(&img, MapKind::Albedo, Codec::Bc7).unwrap();
    assert!(t.srgb);
    assert!(q.psnr > 35.0, "{q:?}");
    let chain = crate::mip::srgb_chain(m.albedo.as_raw(), 64, 64);
    for (k, level) in chain.iter().enumerate().take(3).skip(1) {
        let worst = max_diff(&level.0, &t.decode_level(k), 4, 3);
        assert!(worst <= 12, "level {k} off by {worst}/255");
    }
    // A flat colour is exact (BC7 has modes for it), and its mips stay that colour.
    let flat = DynamicImage::ImageRgba8(image::RgbaImage::from_pixel(
        8,
        8,
        image::Rgba([200, 40, 90, 255]),
    ));
    let (t, q) = enc(&flat, MapKind::Albedo, Codec::Bc7).unwrap();
    assert!(q.psnr > 45.0, "{q:?}");
    assert_eq!(&t.decode_level(3)[..4], &[200, 40, 90, 255]);
}

#[test]
fn heights_in_r16_are_exact_and_bc4_is_close() {
    let m = builtin(Builtin::Noise, 64);
    let luma: Vec<u16> = m.height.to_luma16();
    let img =
        DynamicImage::ImageLuma16(image::ImageBuffer::from_raw(64, 64, luma.clone()).unwrap());
    let (t, q) = enc(&img, MapKind::Height, Codec::R16).unwrap();
    assert_eq!(q.psnr, f64::INFINITY);
    let back: Vec<u16> = t.levels[0]
        .chunks_exact(2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
        .collect();
    assert_eq!(back, luma);
    // Level 1 is the 2×2 mean (relief's height chain), to within a 16-bit step.
    let chain = crate::mip::height_chain(&m.height.data, 64, 64);
    for (i, b) in t.levels[1].chunks_exact(2).enumerate() {
        let v = u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0;
        assert!((v - chain[1].0[i]).abs() <= 1.0 / 65535.0, "texel {i}");
    }
    // BC4 on a smooth field (the dunes; value noise has texels far apart within a block).
    let d = builtin(Builtin::Dunes, 128);
    let img = DynamicImage::ImageLuma16(
        image::ImageBuffer::from_raw(128, 128, d.height.to_luma16()).unwrap(),
    );
    let (_, q) = enc(&img, MapKind::Height, Codec::Bc4).unwrap();
    assert!(q.psnr > 42.0, "{q:?}");
}

#[test]
fn odd_sizes_pad_their_blocks_and_every_codec_round_trips_through_both_containers() {
    let img = DynamicImage::ImageRgba8(image::RgbaImage::from_fn(37, 23, |x, y| {
        image::Rgba([(x * 7) as u8, (y * 11) as u8, ((x + y) * 5) as u8, 255])
    }));
    for codec in Codec::ALL {
        let kind = if codec.channels() == 4 {
            MapKind::Albedo
        } else {
            MapKind::Data
        };
        let (t, _) = enc(&img, kind, codec).unwrap();
        assert_eq!(t.levels.len(), 6, "{codec}");
        t.check(none()).unwrap();
        for (container, zstd) in [
            (Container::Ktx2, None),
            (Container::Ktx2, Some(3)),
            (Container::Dds, None),
        ] {
            let bytes = write(&t, container, zstd).unwrap();
            assert_eq!(sniff(&bytes), Some(container));
            let back = read(none(), &bytes).unwrap();
            assert_eq!(back, t, "{codec} through {container:?} {zstd:?}");
        }
    }
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

#[test]
fn ktx2_fields_follow_the_specification() {
    let m = builtin(Builtin::Bricks, 64);
    let (t, _) = enc(&normal_image(&m.normal), MapKind::Normal, Codec::Bc5).unwrap();
    let b = ktx2::write(&t, None).unwrap();
    // §3.1 identifier; §3.2–3.7 header.
    assert_eq!(&b[..12], &ktx2::IDENTIFIER);
    assert_eq!(u32_at(&b, 12), 141, "vkFormat VK_FORMAT_BC5_UNORM_BLOCK");
    assert_eq!(u32_at(&b, 16), 1, "typeSize");
    assert_eq!((u32_at(&b, 20), u32_at(&b, 24)), (64, 64));
    assert_eq!(
        (u32_at(&b, 28), u32_at(&b, 32), u32_at(&b, 36)),
        (0, 0, 1),
        "depth, layers, faces"
    );
    assert_eq!(u32_at(&b, 40), 7, "levelCount");
    assert_eq!(u32_at(&b, 44), 0, "no supercompression");
    // §3.8 index: the DFD right after the level index, the key/value data after it.
    let (dfd_off, dfd_len) = (u32_at(&b, 48) as usize, u32_at(&b, 52) as usize);
    assert_eq!(dfd_off, 80 + 24 * 7);
    assert_eq!(u32_at(&b, dfd_off) as usize, dfd_len, "dfdTotalSize");
    let (kvd_off, kvd_len) = (u32_at(&b, 56) as usize, u32_at(&b, 60) as usize);
    assert_eq!(kvd_off, dfd_off + dfd_len);
    let kvd = &b[kvd_off + 4..kvd_off + kvd_len];
    assert!(kvd.starts_with(b"KTXwriter\0relief "), "{kvd:?}");
    assert_eq!(
        (u64_at(&b, 64), u64_at(&b, 72)),
        (0, 0),
        "no supercompression global data"
    );
    // §3.9 level index, level 0 first; §3.12 levels stored smallest first, 16-byte aligned.
    let mut previous_end = 0;
    for k in (0..7).rev() {
        let at = 80 + 24 * k;
        let (offset, length, full) = (u64_at(&b, at), u64_at(&b, at + 8), u64_at(&b, at + 16));
        let (w, h) = t.level_size(k);
        assert_eq!(length as usize, Codec::Bc5.level_bytes(w, h), "level {k}");
        assert_eq!(full, length);
        assert_eq!(offset % 16, 0, "level {k} aligned");
        assert!(offset >= previous_end, "level {k} after the smaller ones");
        previous_end = offset + length;
        assert_eq!(
            &b[offset as usize..(offset + length) as usize],
            &t.levels[k][..]
        );
    }
    assert_eq!(previous_end as usize, b.len());
    // §3.10 DFD, parsed by the ktx2 crate: the BC5 model, linear, 4×4 blocks of 16 bytes.
    let reader = ::ktx2::Reader::new(&b[..]).unwrap();
    let dfd = reader.basic_dfd().unwrap();
    assert_eq!(dfd.color_model, Some(::ktx2::ColorModel::BC5));
    assert_eq!(
        dfd.transfer_function,
        Some(::ktx2::TransferFunction::Linear)
    );
    assert_eq!(dfd.texel_block_dimensions.map(|d| d.get()), [4, 4, 1, 1]);
    assert_eq!(dfd.bytes_planes[0], 16);
    assert_eq!(dfd.sample_information.len(), 2);
    assert_eq!(reader.writer().map(|w| w.starts_with("relief")), Some(true));
    // sRGB BC7 says so; supercompressed levels say their full size.
    let img = DynamicImage::ImageRgba8(m.albedo.clone());
    let (t, _) = enc(&img, MapKind::Albedo, Codec::Bc7).unwrap();
    let b = ktx2::write(&t, Some(10)).unwrap();
    assert_eq!(u32_at(&b, 12), 146, "VK_FORMAT_BC7_SRGB_BLOCK");
    assert_eq!(u32_at(&b, 44), ktx2::ZSTANDARD);
    assert_eq!(
        u64_at(&b, 80 + 16),
        t.levels[0].len() as u64,
        "uncompressedByteLength"
    );
    assert!(u64_at(&b, 80 + 8) < t.levels[0].len() as u64 + 64);
    let reader = ::ktx2::Reader::new(&b[..]).unwrap();
    assert_eq!(
        reader.basic_dfd().unwrap().transfer_function,
        Some(::ktx2::TransferFunction::SRGB)
    );
}

#[test]
fn dds_fields_follow_the_dx10_layout() {
    let m = builtin(Builtin::Bricks, 32);
    let img = DynamicImage::ImageRgba8(m.albedo.clone());
    let (t, _) = enc(&img, MapKind::Albedo, Codec::Bc7).unwrap();
    let b = dds::write(&t).unwrap();
    assert_eq!(&b[..4], b"DDS ");
    assert_eq!(u32_at(&b, 4), 124, "dwSize");
    assert_eq!((u32_at(&b, 12), u32_at(&b, 16)), (32, 32), "height, width");
    assert_eq!(u32_at(&b, 28), 6, "dwMipMapCount");
    assert_eq!(&b[84..88], b"DX10", "ddspf.dwFourCC");
    assert_eq!(u32_at(&b, 128), 99, "DXGI_FORMAT_BC7_UNORM_SRGB");
    assert_eq!(u32_at(&b, 132), 3, "D3D10_RESOURCE_DIMENSION_TEXTURE2D");
    assert_eq!(u32_at(&b, 140), 1, "arraySize");
    assert_eq!(&b[148..], &t.levels.concat()[..], "levels, level 0 first");
}

#[test]
fn what_a_kind_cannot_keep_is_refused_and_bad_files_are_errors() {
    let img = DynamicImage::ImageRgba8(image::RgbaImage::new(8, 8));
    let e = enc(&img, MapKind::Albedo, Codec::Bc5).unwrap_err();
    assert!(e.to_string().contains("bc7, bc1 or rgba8"), "{e}");
    let e = enc(&img, MapKind::Normal, Codec::Bc4).unwrap_err();
    assert!(e.to_string().contains("bc5 or rg8"), "{e}");
    let (t, _) = enc(&img, MapKind::Data, Codec::Bc7).unwrap();
    let good = ktx2::write(&t, None).unwrap();
    // Cut short, a level index past the end, an unknown format: errors naming the file.
    for (i, bytes) in [
        good[..good.len() - 5].to_vec(),
        {
            let mut b = good.clone();
            b[80..88].copy_from_slice(&u64::MAX.to_le_bytes());
            b
        },
        {
            let mut b = good.clone();
            b[12..16].copy_from_slice(&1000u32.to_le_bytes());
            b
        },
        // More levels than the size has (a shift past the width's bits, unchecked).
        {
            let mut b = good.clone();
            b[40..44].copy_from_slice(&40u32.to_le_bytes());
            b
        },
        // A texel block dimension of 255, which the ktx2 crate's parser overflowed on
        // (found by the fuzz suite): an error, not a panic.
        {
            let mut b = good.clone();
            let dfd = u32_at(&b, 48) as usize;
            b[dfd + 16] = 255;
            b
        },
    ]
    .iter()
    .enumerate()
    {
        let e = read(Path::new("bad.ktx2"), bytes).unwrap_err().to_string();
        assert!(e.contains("bad.ktx2"), "case {i}: {e}");
    }
    let e = read(Path::new("x.dds"), b"DDS \x7c\0\0\0garbage")
        .unwrap_err()
        .to_string();
    assert!(e.contains("x.dds"), "{e}");
}
