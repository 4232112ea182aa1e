//! The orbit camera the mouse drives, and projecting points to the window (light markers).

use glam::{Vec2, Vec3};
use relief_core::Mesh;
use relief_render::Camera;

/// An orbit camera: `yaw` about +Y, `pitch` above the XZ plane, `distance` from `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub target: Vec3,
    pub yaw: f32,
    pub pitch: f32,
    pub distance: f32,
    pub fov: f32,
    /// An orthographic view's half-height (a glTF file's orthographic camera); `None`:
    /// perspective.
    pub ortho: Option<f32>,
}

impl Orbit {
    pub fn from_camera(c: &Camera) -> Orbit {
        let d = c.eye - c.target;
        let distance = d.length().max(1e-3);
        Orbit {
            target: c.target,
            yaw: d.x.atan2(d.z),
            pitch: (d.y / distance).clamp(-1.0, 1.0).asin(),
            distance,
            fov: c.fov_y_deg,
            ortho: c.ortho,
        }
    }

    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + Vec3::new(cp * sy, sp, cp * cy) * self.distance
    }

    pub fn camera(&self) -> Camera {
        Camera {
            ortho: self.ortho,
            ..Camera::new(self.eye(), self.target, self.fov)
        }
    }

    /// Left-drag: turn around the target (pixels to radians).
    pub fn rotate(&mut self, delta: Vec2) {
        self.yaw -= delta.x * 0.008;
        self.pitch = (self.pitch + delta.y * 0.008).clamp(-1.55, 1.55);
    }

    /// Middle- or shift-drag: move the target in the view plane, scaled so the surface under the
    /// cursor follows it.
    pub fn pan(&mut self, delta: Vec2, viewport_height: f32) {
        let c = self.camera();
        let view = c.view();
        let right = Vec3::new(view.x_axis.x, view.y_axis.x, view.z_axis.x);
        let up = Vec3::new(view.x_axis.y, view.y_axis.y, view.z_axis.y);
        let half_height = self
            .ortho
            .unwrap_or(self.distance * (self.fov.to_radians() * 0.5).tan());
        let per_pixel = 2.0 * half_height / viewport_height.max(1.0);
        self.target += (-right * delta.x + up * delta.y) * per_pixel;
    }

    /// Wheel: zoom toward the target.
    pub fn zoom(&mut self, scroll: f32) {
        let before = self.distance;
        self.distance = (self.distance * (-scroll * 0.002).exp()).clamp(0.05, 500.0);
        // An orthographic view zooms by its size: the distance alone would not change it.
        if let Some(h) = &mut self.ortho {
            *h *= self.distance / before;
        }
    }
}

/// Half a mesh's bounding diagonal (at least 1e-3).
pub(super) fn radius_of(mesh: &Mesh) -> f32 {
    let (lo, hi) = mesh.bounds();
    ((hi - lo).length() * 0.5).max(1e-3)
}

/// Projects a world point to window pixels (`None` behind the camera).
pub(super) fn project(c: &Camera, aspect: f32, p: Vec3, w: f32, h: f32) -> Option<Vec2> {
    let clip = c.projection(aspect) * c.view() * p.extend(1.0);
    (clip.w > 1e-4).then(|| {
        let n = clip.truncate() / clip.w;
        Vec2::new((n.x * 0.5 + 0.5) * w, (0.5 - n.y * 0.5) * h)
    })
}
