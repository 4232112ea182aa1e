//! Shared helpers of the GPU tests: one device per test binary, a scene builder, image metrics.
#![allow(dead_code)]

use glam::Mat4;
use relief_core::{tangent, Material, Mesh, TangentMethod};
use relief_render::{
    Backend, Camera, Gpu, GpuMaterial, GpuMesh, Light, Object, Offscreen, Scene, Shading,
};
use std::sync::OnceLock;

pub use relief_render::FULL_RESOLUTION;

/// The Vulkan device (lavapipe in CI). A missing adapter fails the test with the renderer's hint.
pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| {
        Gpu::new(Backend::Vulkan).unwrap_or_else(|e| {
            panic!("this test needs a Vulkan adapter (Mesa's lavapipe will do; ./test installs it): {e}")
        })
    })
}

/// A scene description on the CPU; `render` uploads and draws it.
#[derive(Clone)]
pub struct TestScene {
    pub mesh: Mesh,
    pub material: Material,
    pub model: Mat4,
    pub camera: Camera,
    pub lights: Vec<Light>,
    pub shading: Shading,
    pub size: (u32, u32),
    pub msaa: u32,
    pub clear: [f64; 4],
    /// More objects drawn with the main one: (mesh with tangents, material, model matrix).
    pub extra: Vec<(Mesh, Material, Mat4)>,
    /// Whether the main object casts object shadows (the extra ones do).
    pub main_casts_shadow: bool,
    /// Load the materials with GpuMaterial::deferred (the exact fields built when drawn).
    pub deferred: bool,
    /// Upload the height map's texture (false: a one-texel stand-in, GpuMaterial::with_uploads).
    pub height_map: bool,
}

impl TestScene {
    pub fn new(mesh: Mesh, material: Material) -> TestScene {
        let mut mesh = mesh;
        if mesh.tangents.is_none() {
            tangent::generate(&mut mesh, TangentMethod::MikkTSpace);
        }
        TestScene {
            mesh,
            material,
            model: Mat4::IDENTITY,
            camera: Camera::default_view(),
            lights: vec![Light::default_light()],
            // Level 0 everywhere: most tests check the tracer against the full-resolution field;
            // those of the footprint's fields (relief_core::field) set the bias back to 0.
            shading: Shading {
                lod_bias: FULL_RESOLUTION,
                ..Shading::default()
            },
            size: (160, 96),
            msaa: 1,
            clear: [0.0, 0.0, 0.0, 1.0],
            extra: Vec::new(),
            main_casts_shadow: false,
            deferred: false,
            height_map: true,
        }
    }

    pub fn render_on(&self, gpu: &Gpu) -> Image {
        let mut target = Offscreen::new(gpu, self.size.0, self.size.1, self.msaa).unwrap();
        Image {
            width: self.size.0,
            height: self.size.1,
            rgba: self.draw(gpu, |scene| target.render(gpu, scene).unwrap()),
        }
    }

    fn load(&self, gpu: &Gpu, m: &Material) -> GpuMaterial {
        GpuMaterial::with_uploads(gpu, m, !self.deferred, self.height_map).unwrap()
    }

    /// Uploads the scene's objects and hands the assembled [`Scene`] to `f`.
    pub fn draw<R>(&self, gpu: &Gpu, f: impl FnOnce(&Scene) -> R) -> R {
        let mut parts = vec![(
            GpuMesh::new(gpu, &self.mesh, "test mesh").unwrap(),
            self.load(gpu, &self.material),
            self.model,
        )];
        for (m, mat, model) in &self.extra {
            let mut m = m.clone();
            if m.tangents.is_none() {
                tangent::generate(&mut m, TangentMethod::MikkTSpace);
            }
            parts.push((
                GpuMesh::new(gpu, &m, "extra mesh").unwrap(),
                self.load(gpu, mat),
                *model,
            ));
        }
        let objects: Vec<Object> = parts
            .iter()
            .enumerate()
            .map(|(i, (mesh, material, model))| Object {
                mesh,
                material,
                model: *model,
                // The extra objects cast shadows, as the CLI's --add objects do.
                casts_shadow: i > 0 || self.main_casts_shadow,
                // The extra objects are props or the relief's other parts: tiled alike.
                tiles: true,
            })
            .collect();
        let scene = Scene {
            objects: &objects,
            camera: self.camera,
            lights: &self.lights,
            environment: None,
            shading: self.shading,
            clear: self.clear,
            scissor: None,
            viewport: None,
        };
        f(&scene)
    }

    /// This scene with `a` on the whole target, then `b` drawn over the columns from `split_x`
    /// on: the viewer's A/B split.
    pub fn render_split(&self, a: Shading, b: Shading, split_x: u32) -> Image {
        let g = gpu();
        let mut target = Offscreen::new(g, self.size.0, self.size.1, self.msaa).unwrap();
        let rgba = self.draw(g, |scene| {
            let left = Scene {
                shading: a,
                ..*scene
            };
            let right = Scene {
                shading: b,
                scissor: Some([split_x, 0, self.size.0 - split_x, self.size.1]),
                ..*scene
            };
            target.render_layers(g, &[left, right]).unwrap()
        });
        Image {
            width: self.size.0,
            height: self.size.1,
            rgba,
        }
    }

    pub fn render(&self) -> Image {
        self.render_on(gpu())
    }
}

/// RGBA8 pixels, sRGB-encoded, top row first.
#[derive(Clone)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

impl Image {
    pub fn px_at(&self, (x, y): (u32, u32)) -> [u8; 4] {
        self.px(x, y)
    }

    pub fn px(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        self.rgba[i..i + 4].try_into().unwrap()
    }

    pub fn rgb(&self) -> Vec<u8> {
        self.rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect()
    }

    /// Largest per-channel difference, and mean absolute difference over RGB.
    pub fn diff(&self, other: &Image) -> (u8, f64) {
        assert_eq!((self.width, self.height), (other.width, other.height));
        let mut max = 0u8;
        let mut sum = 0u64;
        let mut n = 0u64;
        for (a, b) in self.rgba.chunks_exact(4).zip(other.rgba.chunks_exact(4)) {
            for c in 0..3 {
                let d = a[c].abs_diff(b[c]);
                max = max.max(d);
                sum += d as u64;
                n += 1;
            }
        }
        (max, sum as f64 / n as f64)
    }

    /// The image mirrored left-right.
    pub fn flipped_x(&self) -> Image {
        let mut out = self.clone();
        for y in 0..self.height {
            for x in 0..self.width {
                let s = ((y * self.width + (self.width - 1 - x)) * 4) as usize;
                let d = ((y * self.width + x) * 4) as usize;
                out.rgba[d..d + 4].copy_from_slice(&self.rgba[s..s + 4]);
            }
        }
        out
    }

    /// Mean nv-flip error (0 = identical, 1 = maximally different) against `reference`.
    pub fn flip_mean(&self, reference: &Image) -> f32 {
        let r =
            nv_flip::FlipImageRgb8::with_data(reference.width, reference.height, &reference.rgb());
        let t = nv_flip::FlipImageRgb8::with_data(self.width, self.height, &self.rgb());
        let err = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
        nv_flip::FlipPool::from_image(&err).mean()
    }

    /// Mean of the sRGB luma-ish byte average over a rectangle.
    pub fn mean_in(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> f64 {
        let mut s = 0.0;
        let mut n = 0.0;
        for y in y0..y1 {
            for x in x0..x1 {
                let p = self.px(x, y);
                s += (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0;
                n += 1.0;
            }
        }
        s / n
    }
}
