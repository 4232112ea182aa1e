//! Per-vertex tangent frames `[T.xyz, w]`, three ways.
//!
//! * [`TangentMethod::Edge`]: the seed tutorial's construction: the tangent is an edge of the
//!   triangle (`p1 - p0`), the bitangent `cross(N, T)`. It ignores the UV mapping, so it is only
//!   right when that edge happens to run along `+u`. It is kept so a user can *see* why it fails on
//!   curved, rotated or mirrored UVs.
//! * [`TangentMethod::UvGradient`]: Lengyel's per-face solve of `dP = T du + B dv` (E. Lengyel,
//!   "Computing Tangent Space Basis Vectors for an Arbitrary Mesh", 2001), accumulated per vertex,
//!   Gram-Schmidt orthogonalised against `N`, handedness from the sign of the UV area.
//! * [`TangentMethod::MikkTSpace`]: Mikkelsen's algorithm (M. Mikkelsen, "Simulation of Wrinkled
//!   Surfaces Revisited", 2008), the one Blender, xNormal, Substance and glTF 2.0 use: our own
//!   implementation ([`crate::mikktspace`]), on every core, whose every corner has the bits
//!   `bevy_mikktspace` (a port of the reference C code) gives it; they are stored as they are
//!   (vertices split where corners disagree). The default.
//!
//! **UV origin.** MikkTSpace, like Blender, works with OpenGL UVs (`v` up). Our UVs have a top-left
//! origin (see the crate docs), so every method here works with `v_gl = 1 - v`. Feeding top-left
//! UVs raw would mirror the `v` axis and flip every `w`: a bitangent pointing to the bottom of the
//! image, which inverts the green channel of every OpenGL-convention normal map. The test
//! `raw_top_left_uvs_flip_w` shows it.

use crate::mesh::Mesh;
use glam::{Vec2, Vec3, Vec4};
use std::str::FromStr;

/// How tangent frames are computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TangentMethod {
    /// The tutorial's: one triangle edge as the tangent (wrong across mirrored UVs; kept to show why).
    Edge,
    /// Lengyel's per-triangle UV gradients, accumulated per vertex and orthogonalised.
    UvGradient,
    #[default]
    /// MikkTSpace (Mikkelsen 2008), as glTF 2.0 requires and bakers use.
    MikkTSpace,
}

impl TangentMethod {
    /// Every method.
    pub const ALL: [TangentMethod; 3] = [
        TangentMethod::MikkTSpace,
        TangentMethod::UvGradient,
        TangentMethod::Edge,
    ];
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            TangentMethod::Edge => "edge",
            TangentMethod::UvGradient => "uv-gradient",
            TangentMethod::MikkTSpace => "mikktspace",
        }
    }
}

impl FromStr for TangentMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        TangentMethod::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown tangent method '{s}' (mikktspace, uv-gradient, edge)"))
    }
}

/// The UV the tangent solvers see: OpenGL convention, `v` up.
fn gl_uv(uv: Vec2) -> Vec2 {
    Vec2::new(uv.x, 1.0 - uv.y)
}

/// Twice the signed area of a triangle in (OpenGL-convention) UV space. Positive means the UV
/// layout has the same orientation as the triangle's winding, i.e. tangent handedness `w = +1`.
pub fn uv_area_sign(a: Vec2, b: Vec2, c: Vec2) -> f32 {
    let (a, b, c) = (gl_uv(a), gl_uv(b), gl_uv(c));
    let (d1, d2) = (b - a, c - a);
    d1.x * d2.y - d2.x * d1.y
}

/// Any unit vector perpendicular to `n`, for vertices whose tangent is undetermined (degenerate
/// UVs, or the degenerate faces MikkTSpace reports as `None`). Never NaN, never zero.
pub fn any_perpendicular(n: Vec3) -> Vec3 {
    let n = n.try_normalize().unwrap_or(Vec3::Z);
    let helper = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    (helper - n * n.dot(helper)).normalize()
}

/// Gram-Schmidt `t` against `n`; falls back to [`any_perpendicular`] when `t` is (nearly) parallel
/// to `n`, zero or NaN.
fn orthogonalise(t: Vec3, n: Vec3) -> Vec3 {
    let n = n.try_normalize().unwrap_or(Vec3::Z);
    (t - n * n.dot(t))
        .try_normalize()
        .filter(|v| v.is_finite())
        .unwrap_or_else(|| any_perpendicular(n))
}

/// Generates tangents for `mesh` and stores them in `mesh.tangents`. MikkTSpace and the UV
/// gradients may split vertices (a vertex shared by faces of opposite handedness needs two
/// tangents), so the mesh can grow.
pub fn generate(mesh: &mut Mesh, method: TangentMethod) {
    match method {
        TangentMethod::Edge => mesh.tangents = Some(edge(mesh)),
        TangentMethod::UvGradient => uv_gradient(mesh),
        TangentMethod::MikkTSpace => mikktspace(mesh, true),
    }
}

fn edge(mesh: &Mesh) -> Vec<Vec4> {
    let mut acc = vec![Vec3::ZERO; mesh.vertex_count()];
    for t in 0..mesh.triangle_count() {
        let [a, b, c] = mesh.triangle(t);
        let e = mesh.positions[b] - mesh.positions[a];
        if e.is_finite() {
            for v in [a, b, c] {
                acc[v] += e.normalize_or_zero();
            }
        }
    }
    acc.iter()
        .zip(&mesh.normals)
        .map(|(t, n)| orthogonalise(*t, *n).extend(1.0))
        .collect()
}

/// Lengyel's method, with one frame per vertex *and handedness*: a vertex shared by faces whose
/// UVs are mirrored against each other (a seam of a mirrored layout welded into one vertex) is
/// split, the copy taking the faces of the other handedness, as MikkTSpace splits it. Summing
/// both sides' tangents into one vertex would point it along neither.
fn uv_gradient(mesh: &mut Mesh) {
    let n = mesh.vertex_count();
    // Per vertex, the sums of the faces with UV area of each sign: [positive, negative].
    let mut tan = vec![[Vec3::ZERO; 2]; n];
    let mut bit = vec![[Vec3::ZERO; 2]; n];
    let mut used = vec![[false; 2]; n];
    let mut face_side = vec![0usize; mesh.triangle_count()];
    for (t, face) in face_side.iter_mut().enumerate() {
        let [a, b, c] = mesh.triangle(t);
        let (p0, p1, p2) = (mesh.positions[a], mesh.positions[b], mesh.positions[c]);
        let (w0, w1, w2) = (gl_uv(mesh.uvs[a]), gl_uv(mesh.uvs[b]), gl_uv(mesh.uvs[c]));
        let (e1, e2) = (p1 - p0, p2 - p0);
        let (d1, d2) = (w1 - w0, w2 - w0);
        let r = d1.x * d2.y - d2.x * d1.y;
        // Skip faces with no UV area (the 2x2 system is singular) or no geometric area.
        if !r.is_finite() || r.abs() < 1e-12 || e1.cross(e2).length_squared() < 1e-24 {
            continue;
        }
        // Solve [e1 e2] = [T B] [d1 d2]: T = (e1 d2.y - e2 d1.y) / r, B = (e2 d1.x - e1 d2.x) / r.
        // Dividing by r weights each face by its texel density; the sign of r carries handedness.
        let sdir = (e1 * d2.y - e2 * d1.y) / r;
        let tdir = (e2 * d1.x - e1 * d2.x) / r;
        if !sdir.is_finite() || !tdir.is_finite() {
            continue;
        }
        let side = usize::from(r < 0.0);
        *face = side;
        for v in [a, b, c] {
            tan[v][side] += sdir;
            bit[v][side] += tdir;
            used[v][side] = true;
        }
    }
    let frame = |nrm: Vec3, t: Vec3, b: Vec3| {
        let t = orthogonalise(t, nrm);
        // Handedness: does the accumulated bitangent agree with the right-handed cross(N, T)?
        let w = if nrm.cross(t).dot(b) < 0.0 { -1.0 } else { 1.0 };
        t.extend(w)
    };
    // A vertex keeps the side its faces of positive area gave it (or the only side it has); a
    // vertex with both gets a copy for its negative faces.
    let mut copy_of: Vec<Option<u32>> = vec![None; n];
    let mut tangents: Vec<Vec4> = (0..n)
        .map(|i| {
            let side = usize::from(!used[i][0] && used[i][1]);
            frame(mesh.normals[i], tan[i][side], bit[i][side])
        })
        .collect();
    for i in 0..n {
        if used[i][0] && used[i][1] {
            copy_of[i] = Some(mesh.duplicate_vertex(i));
            tangents.push(frame(mesh.normals[i], tan[i][1], bit[i][1]));
        }
    }
    for (t, &side) in face_side.iter().enumerate() {
        if side == 1 {
            for corner in &mut mesh.indices[t * 3..t * 3 + 3] {
                if let Some(copy) = copy_of[*corner as usize] {
                    *corner = copy;
                }
            }
        }
    }
    mesh.tangents = Some(tangents);
}

/// MikkTSpace. `flip_v = false` feeds the top-left UVs raw; only the test that demonstrates the
/// resulting handedness flip uses it.
fn mikktspace(mesh: &mut Mesh, flip_v: bool) {
    // (`flip_v` reads each UV as `gl_uv` gives it.)
    let corners = crate::mikktspace::generate(&crate::mikktspace::Corners {
        indices: &mesh.indices,
        positions: &mesh.positions,
        normals: &mesh.normals,
        uvs: &mesh.uvs,
        flip_v,
    });
    // MikkTSpace answers per face corner, and its answer is used as it is, bit for bit (what
    // bakers match); only a corner it reports as degenerate (or a non-finite answer, from a NaN
    // input) gets a fallback perpendicular to the normal. Corners sharing an index usually agree
    // exactly; where they do not (a vertex on a mirror seam shared by faces of both handedness),
    // the vertex is split, one copy per distinct answer.
    let n = mesh.vertex_count();
    let mut assigned: Vec<Option<Vec4>> = vec![None; n];
    let mut splits: std::collections::HashMap<(u32, [u32; 4]), u32> = Default::default();
    let mut tangents: Vec<Vec4> = vec![Vec4::ZERO; n];
    for (corner, ts) in corners.iter().enumerate() {
        let vi = mesh.indices[corner] as usize;
        let t = match ts {
            Some(t) if Vec4::from(*t).is_finite() => Vec4::from(*t),
            _ => any_perpendicular(mesh.normals[vi]).extend(1.0),
        };
        match assigned[vi] {
            None => {
                assigned[vi] = Some(t);
                tangents[vi] = t;
            }
            Some(prev) if prev.to_array().map(f32::to_bits) == t.to_array().map(f32::to_bits) => {}
            Some(_) => {
                let key = (vi as u32, t.to_array().map(f32::to_bits));
                let new = *splits.entry(key).or_insert_with(|| {
                    tangents.push(t);
                    mesh.duplicate_vertex(vi)
                });
                mesh.indices[corner] = new;
            }
        }
    }
    mesh.tangents = Some(tangents);
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The mesh as bevy_mikktspace reads it: the reference our MikkTSpace matches.
    struct MikkMesh<'a> {
        mesh: &'a Mesh,
        flip_v: bool,
        corners: Vec<Option<[f32; 4]>>,
    }

    impl bevy_mikktspace::Geometry for MikkMesh<'_> {
        fn num_faces(&self) -> usize {
            self.mesh.triangle_count()
        }
        fn num_vertices_of_face(&self, _face: usize) -> usize {
            3
        }
        fn position(&self, face: usize, vert: usize) -> [f32; 3] {
            self.mesh.positions[self.mesh.indices[face * 3 + vert] as usize].to_array()
        }
        fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
            self.mesh.normals[self.mesh.indices[face * 3 + vert] as usize].to_array()
        }
        fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
            let uv = self.mesh.uvs[self.mesh.indices[face * 3 + vert] as usize];
            if self.flip_v {
                gl_uv(uv).to_array()
            } else {
                uv.to_array()
            }
        }
        fn set_tangent(
            &mut self,
            ts: Option<bevy_mikktspace::TangentSpace>,
            face: usize,
            vert: usize,
        ) {
            self.corners[face * 3 + vert] = ts.map(|t| t.tangent_encoded());
        }
    }

    fn with(mut m: Mesh, method: TangentMethod) -> Mesh {
        generate(&mut m, method);
        m
    }

    #[test]
    fn mikktspace_on_the_quad_is_plus_x_right_handed() {
        let m = with(Mesh::quad(), TangentMethod::MikkTSpace);
        for t in m.tangents.unwrap() {
            assert!((t.truncate() - Vec3::X).length() < 1e-5, "{t}");
            assert_eq!(t.w, 1.0);
        }
    }

    #[test]
    fn bitangent_points_to_the_top_of_the_image() {
        // On the quad the image's top edge (v = 0) is at z = -1, so B = w cross(N, T) = -Z.
        for method in [TangentMethod::MikkTSpace, TangentMethod::UvGradient] {
            let m = with(Mesh::quad(), method);
            for (t, n) in m.tangents.unwrap().iter().zip(&m.normals) {
                let b = t.w * n.cross(t.truncate());
                assert!((b - Vec3::NEG_Z).length() < 1e-5, "{method:?}: {b}");
            }
        }
    }

    #[test]
    fn raw_top_left_uvs_flip_w() {
        let mut m = Mesh::quad();
        mikktspace(&mut m, false);
        assert!(m.tangents.unwrap().iter().all(|t| t.w == -1.0));
    }

    #[test]
    fn mirrored_uvs_give_both_signs_with_mikktspace_and_uv_gradient() {
        for method in [TangentMethod::MikkTSpace, TangentMethod::UvGradient] {
            let mut m = Mesh::grid(4, 2, 1.0);
            m.mirror_uvs_right_half();
            let m = with(m, method);
            let ts = m.tangents.as_ref().unwrap();
            for (p, t) in m.positions.iter().zip(ts) {
                if p.x > 0.1 {
                    assert_eq!(t.w, -1.0, "{method:?} right half at {p}");
                    // Mirrored u runs toward -X.
                    assert!((t.truncate() - Vec3::NEG_X).length() < 1e-4);
                } else if p.x < -0.1 {
                    assert_eq!(t.w, 1.0, "{method:?} left half at {p}");
                }
            }
            assert!(ts.iter().any(|t| t.w < 0.0) && ts.iter().any(|t| t.w > 0.0));
        }
    }

    #[test]
    fn welded_mirror_seams_get_a_frame_per_side() {
        // The grid's seam column is one vertex shared by faces of both handedness: each face's
        // corners must carry that face's frame (u along +X left, -X right), never the sum of both.
        for method in [TangentMethod::MikkTSpace, TangentMethod::UvGradient] {
            let mut m = Mesh::grid(4, 2, 1.0);
            m.mirror_uvs_right_half();
            let before = m.vertex_count();
            let m = with(m, method);
            assert!(
                m.vertex_count() > before,
                "{method:?}: the seam was not split"
            );
            let ts = m.tangents.as_ref().unwrap();
            for f in 0..m.triangle_count() {
                let [a, b, c] = m.triangle(f);
                let sign = uv_area_sign(m.uvs[a], m.uvs[b], m.uvs[c]).signum();
                for v in [a, b, c] {
                    let want = Vec3::X * sign;
                    assert_eq!(ts[v].w, sign, "{method:?} face {f} vertex {v}");
                    assert!(
                        (ts[v].truncate() - want).length() < 1e-4,
                        "{method:?} face {f}: {}",
                        ts[v]
                    );
                }
            }
        }
    }

    #[test]
    fn mikktspace_tangents_are_the_reference_bits() {
        // Every corner's tangent is bevy_mikktspace's answer for it, bit for bit, on a mirrored
        // grid and a sphere (curved, with a UV seam).
        let mut grid = Mesh::grid(6, 3, 1.0);
        grid.mirror_uvs_right_half();
        for mesh in [grid, Mesh::sphere(24, 12), Mesh::torus(1.0, 0.3, 16, 8)] {
            let mut g = MikkMesh {
                mesh: &mesh,
                flip_v: true,
                corners: vec![None; mesh.indices.len()],
            };
            let _ = bevy_mikktspace::generate_tangents(&mut g);
            let reference = g.corners;
            let out = with(mesh.clone(), TangentMethod::MikkTSpace);
            let ts = out.tangents.as_ref().unwrap();
            for (corner, r) in reference.iter().enumerate() {
                let Some(r) = r else { continue };
                let got = ts[out.indices[corner] as usize];
                assert_eq!(
                    got.to_array().map(f32::to_bits),
                    r.map(f32::to_bits),
                    "corner {corner}"
                );
            }
        }
    }

    #[test]
    fn edge_method_follows_edges_not_uvs() {
        // The quad's first triangle edges run along +Z and the diagonal, not along +u: the
        // tutorial's construction gives a tangent that is not the UV direction.
        let m = with(Mesh::quad(), TangentMethod::Edge);
        assert!(m
            .tangents
            .unwrap()
            .iter()
            .any(|t| (t.truncate() - Vec3::X).length() > 0.1));
    }

    #[test]
    fn edge_method_is_wrong_on_mirrored_uvs() {
        let mut m = Mesh::grid(4, 2, 1.0);
        m.mirror_uvs_right_half();
        let m = with(m, TangentMethod::Edge);
        assert!(m.tangents.unwrap().iter().all(|t| t.w == 1.0));
    }

    #[test]
    fn degenerate_faces_never_give_nan_or_zero_tangents() {
        let mut m = Mesh::quad();
        // One triangle collapsed in space, another with all-equal UVs, one NaN-free but tiny.
        m.positions.push(Vec3::ZERO);
        m.positions.push(Vec3::ZERO);
        m.positions.push(Vec3::ZERO);
        for _ in 0..3 {
            m.normals.push(Vec3::Y);
            m.uvs.push(Vec2::splat(0.5));
        }
        m.indices.extend_from_slice(&[4, 5, 6]);
        m.uvs[0] = m.uvs[1];
        for method in TangentMethod::ALL {
            let m = with(m.clone(), method);
            for t in m.tangents.unwrap() {
                assert!(t.is_finite(), "{method:?}");
                assert!((t.truncate().length() - 1.0).abs() < 1e-4, "{method:?}");
                assert!(t.w == 1.0 || t.w == -1.0);
            }
        }
    }

    #[test]
    fn sphere_tangents_follow_u() {
        let m = with(Mesh::sphere(32, 16), TangentMethod::MikkTSpace);
        let ts = m.tangents.as_ref().unwrap();
        for ((p, t), n) in m.positions.iter().zip(ts).zip(&m.normals) {
            if p.y.abs() < 0.5 {
                // d/du of (sin phi, _, cos phi) is (cos phi, 0, -sin phi): horizontal.
                let expect = Vec3::new(p.z, 0.0, -p.x).normalize();
                assert!((t.truncate() - expect).length() < 0.05, "{p} {t}");
                assert_eq!(t.w, 1.0);
                assert!(t.truncate().dot(*n).abs() < 1e-4);
            }
        }
    }

    fn arb_vec3() -> impl Strategy<Value = Vec3> {
        (-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
    }
    fn arb_vec2() -> impl Strategy<Value = Vec2> {
        (-4.0f32..4.0, -4.0f32..4.0).prop_map(|(x, y)| Vec2::new(x, y))
    }

    fn triangle(p: [Vec3; 3], uv: [Vec2; 3]) -> Mesh {
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        Mesh {
            positions: p.to_vec(),
            normals: vec![n; 3],
            uvs: uv.to_vec(),
            uvs1: None,
            tangents: None,
            colors: None,
            indices: vec![0, 1, 2],
        }
    }

    fn well_formed(p: &[Vec3; 3], uv: &[Vec2; 3]) -> bool {
        let area = (p[1] - p[0]).cross(p[2] - p[0]).length();
        let e = [
            (p[1] - p[0]).length(),
            (p[2] - p[0]).length(),
            (p[2] - p[1]).length(),
        ];
        let uva = uv_area_sign(uv[0], uv[1], uv[2]).abs();
        let uvl = [
            (uv[1] - uv[0]).length(),
            (uv[2] - uv[0]).length(),
            (uv[2] - uv[1]).length(),
        ];
        // Not nearly degenerate in space or UV (sin of the smallest angle bounded away from 0).
        area > 0.05 * e.iter().cloned().fold(0.0, f32::max).powi(2)
            && uva > 0.05 * uvl.iter().cloned().fold(0.0, f32::max).powi(2)
    }

    proptest! {
        #[test]
        fn frames_are_orthonormal_and_w_is_the_uv_area_sign(
            p0 in arb_vec3(), p1 in arb_vec3(), p2 in arb_vec3(),
            u0 in arb_vec2(), u1 in arb_vec2(), u2 in arb_vec2(),
        ) {
            let (p, uv) = ([p0, p1, p2], [u0, u1, u2]);
            prop_assume!(well_formed(&p, &uv));
            let sign = uv_area_sign(u0, u1, u2).signum();
            for method in [TangentMethod::MikkTSpace, TangentMethod::UvGradient] {
                let m = with(triangle(p, uv), method);
                for (t, n) in m.tangents.unwrap().iter().zip(&m.normals) {
                    let b = t.w * n.cross(t.truncate());
                    prop_assert!((t.truncate().length() - 1.0).abs() < 1e-4);
                    prop_assert!((b.length() - 1.0).abs() < 1e-4);
                    prop_assert!(t.truncate().dot(*n).abs() < 1e-4);
                    prop_assert!(b.dot(*n).abs() < 1e-4);
                    prop_assert_eq!(t.w, sign, "{:?}", method);
                }
            }
        }

        #[test]
        fn edge_frames_are_orthonormal(
            p0 in arb_vec3(), p1 in arb_vec3(), p2 in arb_vec3(),
            u0 in arb_vec2(), u1 in arb_vec2(), u2 in arb_vec2(),
        ) {
            let (p, uv) = ([p0, p1, p2], [u0, u1, u2]);
            prop_assume!(well_formed(&p, &uv));
            let m = with(triangle(p, uv), TangentMethod::Edge);
            for (t, n) in m.tangents.unwrap().iter().zip(&m.normals) {
                prop_assert!((t.truncate().length() - 1.0).abs() < 1e-4);
                prop_assert!(t.truncate().dot(*n).abs() < 1e-4);
            }
        }
    }
}
