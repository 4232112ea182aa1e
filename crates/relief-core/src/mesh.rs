//! Indexed triangle meshes and the built-in generators.
//!
//! Every generator winds its triangles counter-clockwise seen from outside, so that the geometric
//! normal `cross(p1 - p0, p2 - p0)` agrees with the vertex normal, and lays out UVs with the
//! top-left origin described in the crate docs.

use crate::error::{CoreError, Result};
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use std::f32::consts::{PI, TAU};

/// An indexed triangle mesh. `tangents`, when present, are `[T.xyz, w]` per vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions (model space).
    pub positions: Vec<Vec3>,
    /// Unit vertex normals.
    pub normals: Vec<Vec3>,
    /// Texture coordinates, `v = 0` at the top of the image.
    pub uvs: Vec<Vec2>,
    /// A second texture-coordinate set for the albedo, when a glTF material reads its base
    /// colour through a different set than its normal map (`None`: the albedo uses `uvs`).
    pub uvs1: Option<Vec<Vec2>>,
    /// Per-vertex tangents `[T.xyz, w]`, `B = w · cross(N, T)` (glTF 2.0 §3.7.2.1); `None` until generated ([`crate::tangent::generate`]).
    pub tangents: Option<Vec<Vec4>>,
    /// Per-vertex linear RGBA colours that multiply the base colour (a glTF's `COLOR_0`, glTF
    /// 2.0 §3.7.2.1); `None`: white.
    pub colors: Option<Vec<Vec4>>,
    /// Triangle list, three indices per triangle, counter-clockwise from the front.
    pub indices: Vec<u32>,
}

impl Mesh {
    /// How many vertices it has.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// How many triangles it has.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The three vertex indices of triangle `t`.
    pub fn triangle(&self, t: usize) -> [usize; 3] {
        let i = &self.indices[3 * t..3 * t + 3];
        [i[0] as usize, i[1] as usize, i[2] as usize]
    }

    /// Checks what the renderer relies on; `what` names the mesh in the message.
    ///
    /// Refused: attribute arrays of different lengths, indices out of range or not a multiple of
    /// three, NaN or infinite values anywhere, and meshes whose triangles all have zero area.
    /// Individual degenerate triangles are allowed (they occur in real assets); tangent generation
    /// copes with them.
    pub fn validate(&self, what: &str) -> Result<()> {
        let bad = |reason: String| Err(CoreError::invalid(what, reason));
        let n = self.positions.len();
        if n == 0 || self.indices.is_empty() {
            return bad("mesh has no triangles".into());
        }
        if self.normals.len() != n || self.uvs.len() != n {
            return bad(format!(
                "attribute counts differ: {} positions, {} normals, {} UVs",
                n,
                self.normals.len(),
                self.uvs.len()
            ));
        }
        if let Some(u) = &self.uvs1 {
            if u.len() != n {
                return bad(format!("{} second-set UVs for {} vertices", u.len(), n));
            }
            if let Some(i) = u.iter().position(|v| !v.is_finite()) {
                return bad(format!("second-set UV {i} is not finite"));
            }
        }
        if let Some(c) = &self.colors {
            if c.len() != n {
                return bad(format!("{} vertex colours for {} vertices", c.len(), n));
            }
            if let Some(i) = c.iter().position(|c| !c.is_finite()) {
                return bad(format!("colour of vertex {i} is NaN or infinite"));
            }
        }
        if let Some(t) = &self.tangents {
            if t.len() != n {
                return bad(format!("{} tangents for {} vertices", t.len(), n));
            }
            if let Some(i) = t.iter().position(|t| !t.is_finite()) {
                return bad(format!("tangent of vertex {i} is NaN or infinite"));
            }
        }
        if !self.indices.len().is_multiple_of(3) {
            return bad(format!(
                "index count {} is not a multiple of 3",
                self.indices.len()
            ));
        }
        if let Some(&i) = self.indices.iter().find(|&&i| i as usize >= n) {
            return bad(format!("index {i} out of range ({n} vertices)"));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return bad(format!("position of vertex {i} is NaN or infinite"));
        }
        if let Some(i) = self.normals.iter().position(|p| !p.is_finite()) {
            return bad(format!("normal of vertex {i} is NaN or infinite"));
        }
        if let Some(i) = self.uvs.iter().position(|p| !p.is_finite()) {
            return bad(format!("UV of vertex {i} is NaN or infinite"));
        }
        if self.degenerate_triangles().0 == self.triangle_count() {
            return bad("every triangle is degenerate (zero area)".into());
        }
        Ok(())
    }

    /// How many triangles have zero area in space (they draw nothing), and how many others
    /// have zero area in UV (their tangents are undetermined, so they get a fallback frame).
    pub fn degenerate_triangles(&self) -> (usize, usize) {
        let (mut space, mut uv) = (0, 0);
        for t in 0..self.triangle_count() {
            let [a, b, c] = self.triangle(t);
            let p = &self.positions;
            if (p[b] - p[a]).cross(p[c] - p[a]).length_squared() <= 1e-20 {
                space += 1;
                continue;
            }
            let w = &self.uvs;
            if (w[b] - w[a]).perp_dot(w[c] - w[a]).abs() <= 1e-12 {
                uv += 1;
            }
        }
        (space, uv)
    }

    /// Appends a copy of vertex `i` (every attribute but the tangent, which the caller sets)
    /// and returns its index: for splitting a vertex that two tangent frames share.
    pub fn duplicate_vertex(&mut self, i: usize) -> u32 {
        self.positions.push(self.positions[i]);
        self.normals.push(self.normals[i]);
        self.uvs.push(self.uvs[i]);
        if let Some(u1) = &mut self.uvs1 {
            u1.push(u1[i]);
        }
        if let Some(c) = &mut self.colors {
            c.push(c[i]);
        }
        (self.positions.len() - 1) as u32
    }

    /// Area-weighted smooth vertex normals, for meshes that come without normals.
    pub fn compute_smooth_normals(&mut self) {
        let mut acc = vec![Vec3::ZERO; self.positions.len()];
        for t in 0..self.triangle_count() {
            let [a, b, c] = self.triangle(t);
            let p = &self.positions;
            // The unnormalised cross product weights each face by twice its area.
            let n = (p[b] - p[a]).cross(p[c] - p[a]);
            if n.is_finite() {
                acc[a] += n;
                acc[b] += n;
                acc[c] += n;
            }
        }
        self.normals = acc
            .into_iter()
            .map(|n| n.try_normalize().unwrap_or(Vec3::Z))
            .collect();
    }

    /// Applies an affine transform: positions by `m`, normals by its inverse transpose (the normal
    /// matrix), tangents by `m` (tangents are directions in the surface, so they transform like
    /// edges). The handedness `w` flips when `m` mirrors space.
    pub fn transform(&mut self, m: Mat4) {
        let m3 = Mat3::from_mat4(m);
        let normal_matrix = m3.inverse().transpose();
        let mirror = m3.determinant() < 0.0;
        for p in &mut self.positions {
            *p = m.transform_point3(*p);
        }
        for n in &mut self.normals {
            *n = (normal_matrix * *n).try_normalize().unwrap_or(Vec3::Z);
        }
        if let Some(ts) = &mut self.tangents {
            for t in ts {
                let d = (m3 * t.truncate()).try_normalize().unwrap_or(Vec3::X);
                let w = if mirror { -t.w } else { t.w };
                *t = d.extend(w);
            }
        }
        if mirror {
            // Keep counter-clockwise winding seen from outside.
            for tri in self.indices.chunks_exact_mut(3) {
                tri.swap(1, 2);
            }
        }
    }

    /// Axis-aligned bounds `(min, max)`.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        )
    }

    /// The tutorial's flat textured surface: a 2×2 square in the XZ plane facing +Y, one texture
    /// repeat, `u` along +X and `v` along +Z (so the image's top edge is the far side, `z = -1`).
    pub fn quad() -> Mesh {
        Mesh::grid(1, 1, 1.0)
    }

    /// A `nx × nz` grid version of [`Mesh::quad`] with `repeat` texture repeats.
    pub fn grid(nx: u32, nz: u32, repeat: f32) -> Mesh {
        let mut m = Mesh::default();
        for j in 0..=nz {
            for i in 0..=nx {
                let s = i as f32 / nx as f32;
                let t = j as f32 / nz as f32;
                m.positions
                    .push(Vec3::new(2.0 * s - 1.0, 0.0, 2.0 * t - 1.0));
                m.normals.push(Vec3::Y);
                m.uvs.push(Vec2::new(s, t) * repeat);
            }
        }
        let row = nx + 1;
        for j in 0..nz {
            for i in 0..nx {
                let a = j * row + i;
                let (b, c, d) = (a + 1, a + row, a + row + 1);
                // Seen from +Y, (a, c, b) runs counter-clockwise: a=(-,-), c=(-,+z), b=(+x,-).
                m.indices.extend_from_slice(&[a, c, b, b, c, d]);
            }
        }
        m
    }

    /// A unit cube (half-extent 1) with 24 vertices: each face has its own UV square.
    pub fn cube() -> Mesh {
        let mut m = Mesh::default();
        // (normal, u axis, v axis): u runs left-to-right and v top-to-bottom seen from outside.
        let faces = [
            (Vec3::X, Vec3::NEG_Z, Vec3::NEG_Y),
            (Vec3::NEG_X, Vec3::Z, Vec3::NEG_Y),
            (Vec3::Y, Vec3::X, Vec3::Z),
            (Vec3::NEG_Y, Vec3::X, Vec3::NEG_Z),
            (Vec3::Z, Vec3::X, Vec3::NEG_Y),
            (Vec3::NEG_Z, Vec3::NEG_X, Vec3::NEG_Y),
        ];
        for (n, u, v) in faces {
            let base = m.positions.len() as u32;
            for (s, t) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
                let p = n + u * (2.0 * s - 1.0) + v * (2.0 * t - 1.0);
                m.positions.push(p);
                m.normals.push(n);
                m.uvs.push(Vec2::new(s, t));
            }
            // Seen from outside, u is right and v is down, so (0,0) (0,1) (1,0) is CCW.
            m.indices
                .extend_from_slice(&[base, base + 2, base + 1, base + 1, base + 2, base + 3]);
        }
        m
    }

    /// A UV sphere of radius 1. `u` wraps once around +Y (a seam of duplicated vertices at
    /// `u = 0/1`), `v` runs from the north pole (top of the image) to the south pole.
    pub fn sphere(segments: u32, rings: u32) -> Mesh {
        let mut m = Mesh::default();
        for r in 0..=rings {
            let v = r as f32 / rings as f32;
            let theta = v * PI;
            for s in 0..=segments {
                let u = s as f32 / segments as f32;
                let phi = u * TAU;
                // phi increases clockwise seen from +Y so that u increases left-to-right seen
                // from outside.
                let n = Vec3::new(
                    theta.sin() * phi.sin(),
                    theta.cos(),
                    theta.sin() * phi.cos(),
                );
                m.positions.push(n);
                m.normals.push(n);
                m.uvs.push(Vec2::new(u, v));
            }
        }
        let row = segments + 1;
        for r in 0..rings {
            for s in 0..segments {
                let a = r * row + s;
                let (b, c, d) = (a + 1, a + row, a + row + 1);
                if r != 0 {
                    m.indices.extend_from_slice(&[a, c, b]);
                }
                if r != rings - 1 {
                    m.indices.extend_from_slice(&[b, c, d]);
                }
            }
        }
        m
    }

    /// A torus around +Y with major radius `major` and tube radius `minor`.
    pub fn torus(major: f32, minor: f32, segments: u32, sides: u32) -> Mesh {
        let mut m = Mesh::default();
        for i in 0..=sides {
            let v = i as f32 / sides as f32;
            let psi = v * TAU;
            for j in 0..=segments {
                let u = j as f32 / segments as f32;
                let phi = u * TAU;
                let ring = Vec3::new(phi.sin(), 0.0, phi.cos());
                // psi = 0 is the top of the tube; increasing psi goes outward and down, so v runs
                // down the outer side seen from outside.
                let n = ring * psi.sin() + Vec3::Y * psi.cos();
                m.positions.push(ring * major + n * minor);
                m.normals.push(n);
                m.uvs.push(Vec2::new(u, v * 2.0));
            }
        }
        let row = segments + 1;
        for i in 0..sides {
            for j in 0..segments {
                let a = i * row + j;
                let (b, c, d) = (a + 1, a + row, a + row + 1);
                m.indices.extend_from_slice(&[a, c, b, b, c, d]);
            }
        }
        m
    }

    /// Mirrors the texture coordinates of every vertex with `x > 0` around `u = 0.5`, the layout
    /// artists use to share one half of a texture between both halves of a symmetric model. Used to
    /// test handedness: the right half then has tangent-space handedness `w = -1`.
    pub fn mirror_uvs_right_half(&mut self) {
        // Vertices on the seam (x = 0) keep their UV, which is the same on both sides.
        for (p, uv) in self.positions.iter().zip(self.uvs.iter_mut()) {
            if p.x > 1e-6 {
                uv.x = 1.0 - uv.x;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn winding_agrees(m: &Mesh) -> bool {
        (0..m.triangle_count()).all(|t| {
            let [a, b, c] = m.triangle(t);
            let g = (m.positions[b] - m.positions[a]).cross(m.positions[c] - m.positions[a]);
            let n = m.normals[a] + m.normals[b] + m.normals[c];
            g.length_squared() < 1e-12 || g.dot(n) > 0.0
        })
    }

    #[test]
    fn generators_are_valid_and_wound_outward() {
        for (name, m) in [
            ("quad", Mesh::quad()),
            ("grid", Mesh::grid(4, 3, 2.0)),
            ("cube", Mesh::cube()),
            ("sphere", Mesh::sphere(24, 12)),
            ("torus", Mesh::torus(1.0, 0.35, 32, 16)),
        ] {
            m.validate(name).unwrap();
            assert!(winding_agrees(&m), "{name} winding");
            for n in &m.normals {
                assert!((n.length() - 1.0).abs() < 1e-5, "{name} normal length");
            }
        }
    }

    #[test]
    fn sphere_and_torus_normals_point_outward() {
        let s = Mesh::sphere(16, 8);
        for (p, n) in s.positions.iter().zip(&s.normals) {
            assert!((p.normalize() - *n).length() < 1e-5);
        }
        let t = Mesh::torus(1.0, 0.3, 16, 8);
        for (p, n) in t.positions.iter().zip(&t.normals) {
            let ring = Vec3::new(p.x, 0.0, p.z).normalize();
            let c = ring * 1.0;
            assert!(((*p - c).normalize() - *n).length() < 1e-4);
        }
    }

    #[test]
    fn smooth_normals_of_a_quad_face_up() {
        let mut m = Mesh::quad();
        m.normals.clear();
        m.compute_smooth_normals();
        for n in &m.normals {
            assert!((*n - Vec3::Y).length() < 1e-6);
        }
    }

    #[test]
    fn validate_rejects_bad_meshes() {
        let mut m = Mesh::quad();
        m.positions[1].x = f32::NAN;
        let e = m.validate("nan.obj").unwrap_err().to_string();
        assert!(e.contains("nan.obj") && e.contains("NaN"), "{e}");
        let mut m = Mesh::quad();
        m.indices[0] = 99;
        assert!(m
            .validate("x")
            .unwrap_err()
            .to_string()
            .contains("out of range"));
        let mut m = Mesh::quad();
        for p in &mut m.positions {
            *p = Vec3::ZERO;
        }
        assert!(m
            .validate("x")
            .unwrap_err()
            .to_string()
            .contains("degenerate"));
    }

    #[test]
    fn transform_uses_the_normal_matrix() {
        let mut m = Mesh::sphere(16, 8);
        m.transform(Mat4::from_scale(Vec3::new(2.0, 1.0, 1.0)));
        // On an ellipsoid x²/4 + y² + z² = 1 the normal is proportional to (x/4, y, z).
        for (p, n) in m.positions.iter().zip(&m.normals) {
            let expect = Vec3::new(p.x / 4.0, p.y, p.z).normalize();
            assert!((expect - *n).length() < 1e-4);
        }
    }
}
