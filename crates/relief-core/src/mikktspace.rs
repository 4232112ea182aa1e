//! MikkTSpace (M. Mikkelsen, "Simulation of Wrinkled Surfaces Revisited", 2008), our own
//! implementation for triangle lists, giving every corner the bits `bevy_mikktspace` 1.0 (a port
//! of Mikkelsen's reference C code, what bakers and glTF's tangent rule follow) gives it, in
//! a fraction of its time: the per-triangle and per-group work runs on every core, and the
//! searches the reference does by scanning (a degenerate triangle's donor corner) are lookups.
//!
//! The reference's output depends on more than the mesh's geometry, and what it depends on is
//! reproduced here step for step:
//! * which corners are welded (equal position, normal and UV) and which of them stands for
//!   the rest: the representative is the first in the order its spatial split
//!   (`weld`) leaves them, and the edges are keyed by representatives;
//! * its edge sort: an unstable quicksort by first vertex with a fixed seed, after which the
//!   run of edges with the largest first vertex is left partly unsorted (the reference's
//!   off-by-one, mmikk/MikkTSpace issue 5), so two triangles sharing an edge there may not be
//!   paired as neighbours;
//! * the orientation a UV-degenerate triangle takes from the first group that reaches it in a
//!   depth-first walk.
//!
//! Everything else (the tangent sums, in ascending triangle order, with the angle in f64 as
//! the reference takes it) is a plain function of the sets involved. The tests
//! `our_mikktspace_is_bevy_mikktspace_bit_for_bit` and
//! `random_soups_match_bevy_mikktspace_bit_for_bit` compare every corner's bits with
//! `bevy_mikktspace` on meshes with seams, mirrors, degenerate and UV-less faces, and on
//! 20 000 random triangle soups.

/// A vector of three f32, with the reference's operation order (dot products left to right,
/// normalisation as a multiply by the reciprocal length).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
struct V3 {
    x: f32,
    y: f32,
    z: f32,
}

impl V3 {
    fn new([x, y, z]: [f32; 3]) -> V3 {
        V3 { x, y, z }
    }
    fn add(self, o: V3) -> V3 {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
    fn sub(self, o: V3) -> V3 {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
    fn scale(self, k: f32) -> V3 {
        V3 {
            x: k * self.x,
            y: k * self.y,
            z: k * self.z,
        }
    }
    fn dot(self, o: V3) -> f32 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    fn length(self) -> f32 {
        self.dot(self).sqrt()
    }
    /// Unit length, or left as it is where every component is zero or subnormal.
    fn normalized_or_zero(self) -> V3 {
        if not_zero(self.x) || not_zero(self.y) || not_zero(self.z) {
            self.scale(1.0 / self.length())
        } else {
            self
        }
    }
    /// `self` with its component along the unit `n` removed.
    fn project(self, n: V3) -> V3 {
        self.sub(n.scale(n.dot(self)))
    }
}

fn not_zero(x: f32) -> bool {
    x.abs() > f32::MIN_POSITIVE
}

/// The input: a triangle list's corners' attributes (three per triangle, in order).
pub struct Corners<'a> {
    /// Per triangle, its three vertex indices.
    pub indices: &'a [u32],
    /// Per vertex.
    pub positions: &'a [glam::Vec3],
    /// Per vertex (unit).
    pub normals: &'a [glam::Vec3],
    /// Per vertex, `v` up (OpenGL's, Blender's).
    pub uvs: &'a [glam::Vec2],
    /// Read each UV as `(u, 1 - v)` (relief's top-left UVs as MikkTSpace's `v` up), so that
    /// no flipped copy of a large mesh is made.
    pub flip_v: bool,
}

impl Corners<'_> {
    fn position(&self, corner: usize) -> [f32; 3] {
        self.positions[self.indices[corner] as usize].to_array()
    }
    fn normal(&self, corner: usize) -> [f32; 3] {
        self.normals[self.indices[corner] as usize].to_array()
    }
    fn uv(&self, corner: usize) -> [f32; 2] {
        let uv = self.uvs[self.indices[corner] as usize];
        [uv.x, if self.flip_v { 1.0 - uv.y } else { uv.y }]
    }
}

/// A triangle's first-order frame and what the grouping needs of it.
#[derive(Clone, Copy)]
struct Tri {
    /// Its index among the triangles (corners `3 face .. 3 face + 3`).
    face: usize,
    s: V3,
    t: V3,
    s_mag: f32,
    t_mag: f32,
    /// Its UV winding is positive.
    preserving: bool,
    /// Too poorly mapped for a frame of its own: joins any group that reaches it.
    any: bool,
    /// Per edge `k` (corner `k` to `k + 1`), the triangle across it, or [`NONE`].
    neighbours: [u32; 3],
    /// Per corner, its group, or [`NONE`].
    groups: [u32; 3],
}

/// No neighbour, no group (64-byte triangles, where options took 96: a million-triangle mesh
/// moves this list several times).
const NONE: u32 = u32::MAX;

/// A corner's tangent as `bevy_mikktspace`'s `tangent_encoded` gives it: xyz and the
/// handedness sign; `None` where the reference leaves the corner without one.
pub type Tangent = Option<[f32; 4]>;

/// MikkTSpace's tangent at every corner of `mesh` (`3 × triangles` of them). Corners are
/// numbered `face << 2 | k` in 32 bits, as the reference numbers them: meshes of up to 2^30
/// triangles (the loaders' memory budget stops far below).
pub fn generate(mesh: &Corners) -> Vec<Tangent> {
    let faces = mesh.indices.len() / 3;
    assert!(
        faces < 1 << 30,
        "{faces} triangles: more than MikkTSpace's corner ids hold"
    );
    // Degenerate triangles (two corners at one position) apart, each list in face order.
    let degenerate_face = |f: usize| {
        let p = [0, 1, 2].map(|k| mesh.position(3 * f + k));
        p[0] == p[1] || p[1] == p[2] || p[2] == p[0]
    };
    let (good, degenerate): (Vec<usize>, Vec<usize>) =
        (0..faces).partition(|&f| !degenerate_face(f));
    let good_count = good.len();
    let mut tris: Vec<Tri> = match good.first() {
        Some(&f) => vec![first_order(mesh, f); good.len()],
        None => Vec::new(),
    };
    crate::par::fill(&good, &mut tris, |&f| first_order(mesh, f));
    // Every corner, good triangles first, as the reference welds them: its own corner id
    // (`face << 2 | k`) or its representative's.
    let order: Vec<usize> = good.iter().chain(&degenerate).copied().collect();
    let mut reps: Vec<usize> = order
        .iter()
        .flat_map(|&f| (0..3).map(move |k| f << 2 | k))
        .collect();
    weld(mesh, &mut reps);
    build_neighbours(&mut tris, &reps[..3 * good_count]);
    let (groups, faces_pool) = build_groups(&mut tris, &reps[..3 * good_count]);
    let mut out: Vec<Tangent> = vec![None; 3 * faces];
    if groups.is_empty() {
        return out;
    }
    // Each group's frame (per corner of its triangles), on every core: groups share nothing.
    let results: Vec<Vec<(usize, [f32; 4])>> = {
        let (tris, reps, pool) = (&tris, &reps, &faces_pool);
        crate::par::runs(&groups, |chunk| {
            let mut out = Vec::new();
            let mut scratch = Scratch::default();
            for (g, group) in chunk {
                let faces = &pool[group.start..group.end];
                group_tangents(mesh, tris, reps, (*g, group, faces), &mut scratch, &mut out);
            }
            out
        })
    };
    for r in results {
        for (corner, t) in r {
            out[corner] = Some(t);
        }
    }
    // A degenerate triangle's corner takes the tangent of the first good corner welded to it.
    if !degenerate.is_empty() {
        let mut first_good = std::collections::HashMap::new();
        for (i, &rep) in reps[..3 * good_count].iter().enumerate() {
            first_good.entry(rep).or_insert(i);
        }
        for (d, &f) in degenerate.iter().enumerate() {
            for k in 0..3 {
                let rep = reps[3 * (good_count + d) + k];
                if let Some(&i) = first_good.get(&rep) {
                    out[3 * f + k] = out[3 * good[i / 3] + i % 3];
                }
            }
        }
    }
    out
}

/// Triangle `f`'s first-order frame (the reference's eq. 18 and 19): the UV derivatives of
/// position, their lengths over the UV area, and whether it is usable.
fn first_order(mesh: &Corners, f: usize) -> Tri {
    let v = [0, 1, 2].map(|k| V3::new(mesh.position(3 * f + k)));
    let tx = [0, 1, 2].map(|k| mesh.uv(3 * f + k));
    let d_tx = [1, 2].map(|t| [0, 1].map(|i| tx[t][i] - tx[0][i]));
    let d_v = [v[1].sub(v[0]), v[2].sub(v[0])];
    let signed = d_tx[0][0] * d_tx[1][1] - d_tx[0][1] * d_tx[1][0];
    let area = signed.abs();
    let s = d_v[0].scale(d_tx[1][1]).sub(d_v[1].scale(d_tx[0][1]));
    let t = d_v[0].scale(-d_tx[1][0]).add(d_v[1].scale(d_tx[0][0]));
    let mut tri = Tri {
        face: f,
        s: V3::default(),
        t: V3::default(),
        s_mag: 0.0,
        t_mag: 0.0,
        preserving: signed > 0.0,
        any: true,
        neighbours: [NONE; 3],
        groups: [NONE; 3],
    };
    if not_zero(area) {
        let sign = if tri.preserving { 1.0 } else { -1.0 };
        tri.s = s.normalized_or_zero().scale(sign);
        tri.t = t.normalized_or_zero().scale(sign);
        tri.s_mag = s.length() / area;
        tri.t_mag = t.length() / area;
        if not_zero(tri.s_mag) && not_zero(tri.t_mag) {
            tri.any = false;
        }
    }
    tri
}

/// The reference's welding: corners with equal position, normal and UV (f32 `==`: NaN never
/// equal) get one representative, the first of them in the order its spatial split leaves
/// them. Corners are bucketed into 2048 slabs along the bounding box's longest axis, each
/// slab split at the middle of its own longest axis until the middle no longer separates its
/// extremes, and in each final cell every corner takes the first earlier equal one's id.
fn weld(mesh: &Corners, reps: &mut [usize]) {
    let position = |id: usize| mesh.position(3 * (id >> 2) + (id & 3));
    let positions: Vec<[f32; 3]> = reps.iter().map(|&id| position(id)).collect();
    let Some((min, max)) = bounds(positions.iter().copied()) else {
        return;
    };
    let d = [0, 1, 2].map(|i| max[i] - min[i]);
    let c = longest(d);
    let buckets: Vec<u16> = (positions.iter())
        .map(|p| {
            let t = (p[c] - min[c]) / d[c];
            ((2048.0 * t.clamp(0.0, 1.0)) as u16).clamp(0, 2047)
        })
        .collect();
    // A stable sort by bucket (the reference's), by counting, straight into slab order.
    let mut starts = [0usize; 2049];
    for &b in &buckets {
        starts[b as usize + 1] += 1;
    }
    for i in 1..2049 {
        starts[i] += starts[i - 1];
    }
    let bounds_of: Vec<usize> = starts.to_vec();
    let mut sorted = vec![
        Temp {
            position: [0.0; 3],
            index: 0
        };
        positions.len()
    ];
    for (index, (&b, &p)) in buckets.iter().zip(&positions).enumerate() {
        let at = &mut starts[b as usize];
        sorted[*at] = Temp {
            position: p,
            index: index as u32,
        };
        *at += 1;
    }
    drop((positions, buckets));
    // The slabs are welded apart (on every core): no two corners of different slabs are equal.
    let mut slabs: Vec<&mut [Temp]> = Vec::new();
    let mut rest: &mut [Temp] = &mut sorted;
    for w in bounds_of.windows(2) {
        let (slab, tail) = std::mem::take(&mut rest).split_at_mut(w[1] - w[0]);
        if !slab.is_empty() {
            slabs.push(slab);
        }
        rest = tail;
    }
    let threads = crate::par::threads();
    let ids: &[usize] = reps;
    let merged: Vec<Vec<(u32, usize)>> = if reps.len() < 8192 || threads < 2 {
        let mut out = Vec::new();
        for slab in slabs.iter_mut() {
            weld_slab(mesh, slab, ids, &mut out);
        }
        vec![out]
    } else {
        let per = slabs.len().div_ceil(threads).max(1);
        std::thread::scope(|scope| {
            let runs: Vec<_> = slabs
                .chunks_mut(per)
                .map(|run| {
                    scope.spawn(move || {
                        let mut out = Vec::new();
                        for slab in run.iter_mut() {
                            weld_slab(mesh, slab, ids, &mut out);
                        }
                        out
                    })
                })
                .collect();
            runs.into_iter()
                .map(|r| r.join().expect("a weld worker panicked"))
                .collect()
        })
    };
    for (index, rep) in merged.into_iter().flatten() {
        reps[index as usize] = rep;
    }
}

/// A corner as [`weld`] sorts it: its position and its place in the list.
#[derive(Clone, Copy)]
struct Temp {
    position: [f32; 3],
    index: u32,
}

/// One slab's welding: split at the middle of its longest axis until that no longer separates
/// its extremes, then in each final cell every corner takes the id (from `ids`, the corners'
/// own) of the first earlier equal one (the class's first: `==` is transitive, NaN never
/// equal), pushed to `out` as (its place, that id).
fn weld_slab(mesh: &Corners, buf: &mut [Temp], ids: &[usize], out: &mut Vec<(u32, usize)>) {
    // An explicit stack in place of the reference's recursion.
    let mut stack = vec![(0usize, buf.len())];
    while let Some((lo, hi)) = stack.pop() {
        let cell = &mut buf[lo..hi];
        if cell.len() < 2 {
            continue;
        }
        let (min, max) = bounds(cell.iter().map(|t| t.position)).expect("two or more");
        let c = longest([0, 1, 2].map(|i| max[i] - min[i]));
        let sep = 0.5 * (max[c] + min[c]);
        if !sep.is_finite() {
            continue;
        }
        if !(min[c] < sep && sep < max[c]) {
            // (Each compared by its own normal and UV: equal under `==` to its
            // representative's, which the reference reads.)
            let attrs = |t: &Temp| {
                let id = ids[t.index as usize];
                (t.position, mesh.normal_of(id), mesh.uv_of(id))
            };
            for l in 1..cell.len() {
                let a = attrs(&cell[l]);
                if let Some(b) = cell[..l].iter().find(|b| attrs(b) == a) {
                    out.push((cell[l].index, ids[b.index as usize]));
                }
            }
            continue;
        }
        // The reference's two-ended partition, swap for swap.
        let key = |cell: &[Temp], i: usize| cell[i].position[c];
        let (mut s, mut e) = (0usize, cell.len());
        while s + 2 <= e {
            let mut a = None;
            while s < e {
                let i = s;
                s += 1;
                if key(cell, i) >= sep {
                    a = Some(i);
                    break;
                }
            }
            let mut b = None;
            while s < e {
                e -= 1;
                if key(cell, e) < sep {
                    b = Some(e);
                    break;
                }
            }
            match (a, b) {
                (Some(a), Some(b)) => {
                    cell.swap(a, b);
                    (s, e) = (a + 1, b);
                }
                (None, Some(b)) => e = b + 1,
                (Some(a), None) => (s, e) = (a, a + 1),
                (None, None) => {}
            }
        }
        let part = if s < e && key(cell, s) < sep {
            s + 1
        } else {
            s
        };
        stack.push((lo + part, hi));
        stack.push((lo, lo + part));
    }
}

impl Corners<'_> {
    fn position_of(&self, id: usize) -> [f32; 3] {
        self.position(3 * (id >> 2) + (id & 3))
    }
    fn normal_of(&self, id: usize) -> [f32; 3] {
        self.normal(3 * (id >> 2) + (id & 3))
    }
    fn uv_of(&self, id: usize) -> [f32; 2] {
        self.uv(3 * (id >> 2) + (id & 3))
    }
}

/// The bounding box (f32 `min` / `max`: NaN components ignored unless all are).
fn bounds(mut points: impl Iterator<Item = [f32; 3]>) -> Option<([f32; 3], [f32; 3])> {
    let first = points.next()?;
    Some(points.fold((first, first), |(mut lo, mut hi), p| {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
        (lo, hi)
    }))
}

/// The reference's longest axis: y if it beats both, else z if it beats x, else x.
fn longest(d: [f32; 3]) -> usize {
    if d[1] > d[0] && d[1] > d[2] {
        1
    } else if d[2] > d[0] {
        2
    } else {
        0
    }
}

#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Edge {
    i0: u32,
    i1: u32,
    f: u32,
}

const SORT_SEED: u32 = 39871946;

/// The reference's quicksort by first vertex (valid, unstable; its pivot from a fixed seed),
/// whose placement of equal keys the edge pairing depends on, carried out only as far as it
/// moves the edges whose key is `max`: those alone keep the order it leaves (the rest are
/// sorted again), and a part whose keys are all below `max` never holds one (linear time in
/// place of the sort's n log n).
fn quick_sort(edges: &mut [Edge], seed: u32, max: u32) {
    // An explicit stack of (range, seed) in place of the reference's recursion, whose depth
    // an adversarial mesh could drive to the edge count; the parts are disjoint, so the order
    // they are taken in does not matter.
    let mut stack = vec![(0usize, edges.len(), seed)];
    while let Some((lo, hi, seed)) = stack.pop() {
        let buf = &mut edges[lo..hi];
        if buf.len() <= 2 {
            if buf.len() == 2 && buf[1].i0 < buf[0].i0 {
                buf.swap(0, 1);
            }
            continue;
        }
        let seed = {
            let t = seed & 31;
            let t = seed.wrapping_shl(t) | seed.wrapping_shr(32u32.wrapping_sub(t));
            seed.wrapping_add(t).wrapping_add(3)
        };
        let pivot = buf[(seed % buf.len() as u32) as usize].i0;
        let (mut a, mut b) = (0usize, buf.len() - 1);
        while a <= b {
            while buf[a].i0 < pivot {
                a += 1;
            }
            while buf[b].i0 > pivot {
                b -= 1;
            }
            if a <= b {
                buf.swap(a, b);
                a += 1;
                if b == 0 {
                    break;
                }
                b -= 1;
            }
        }
        // The lesser part (..=b) holds keys up to the pivot, the greater (a..) from it.
        if pivot >= max {
            stack.push((lo, lo + b + 1, seed));
        }
        stack.push((lo + a, hi, seed));
    }
}

/// A stable least-significant-digit radix sort by (i0, i1), 11 bits a pass over the bits
/// the ids use.
fn radix_sort(edges: &mut Vec<Edge>) {
    let top = edges.iter().map(|e| e.i0.max(e.i1)).max().unwrap_or(0);
    let bits = 32 - top.leading_zeros();
    let mut tmp = edges.clone();
    for key in [|e: &Edge| e.i1, |e: &Edge| e.i0] {
        let mut shift = 0;
        while shift < bits {
            let mut count = [0usize; 2049];
            for e in edges.iter() {
                count[((key(e) >> shift) & 2047) as usize + 1] += 1;
            }
            for i in 1..2049 {
                count[i] += count[i - 1];
            }
            for e in edges.iter() {
                let d = ((key(e) >> shift) & 2047) as usize;
                tmp[count[d]] = *e;
                count[d] += 1;
            }
            std::mem::swap(edges, &mut tmp);
            shift += 11;
        }
    }
}

/// The edge of `tri` (its corners' ids) joining `i0` and `i1`: its slot and its two ends in
/// the triangle's order.
fn edge_of(tri: &[usize], i0: u32, i1: u32) -> (usize, (u32, u32)) {
    (0..3)
        .map(|k| (k, (tri[k] as u32, tri[(k + 1) % 3] as u32)))
        .find(|&(_, (a, b))| (a.min(b), a.max(b)) == (i0.min(i1), i0.max(i1)))
        .expect("the edge is the triangle's")
}

/// Neighbours across edges, as the reference pairs them: edges sorted as its sort leaves them,
/// each paired with the first later edge of the same two vertices in the opposite direction
/// whose slot is free, looking only as far as the run of equal edges reaches.
fn build_neighbours(tris: &mut [Tri], reps: &[usize]) {
    let mut edges: Vec<Edge> = (0..tris.len())
        .flat_map(|f| {
            (0..3).map(move |k| {
                let (a, b) = (reps[3 * f + k] as u32, reps[3 * f + (k + 1) % 3] as u32);
                Edge {
                    i0: a.min(b),
                    i1: a.max(b),
                    f: f as u32,
                }
            })
        })
        .collect();
    let max = edges.iter().map(|e| e.i0).max().unwrap_or(0);
    // Every edge but the last run, sorted by (i0, i1, f): stably by (i0, i1) from face order.
    let mut sorted: Vec<Edge> = edges.iter().filter(|e| e.i0 != max).copied().collect();
    radix_sort(&mut sorted);
    quick_sort(&mut edges, SORT_SEED, max);
    let last = edges
        .iter()
        .rev()
        .take_while(|e| Some(e.i0) == edges.last().map(|l| l.i0))
        .count();
    let split = edges.len() - last;
    debug_assert_eq!(split, sorted.len());
    edges[..split].copy_from_slice(&sorted);
    drop(sorted);
    let rest = &mut edges[split..];
    // In the last run only runs of equal i1 are sorted by face, all but the last of them.
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut s = 0;
    while s < rest.len() {
        let e = s + rest[s..].iter().take_while(|x| x.i1 == rest[s].i1).count();
        runs.push((s, e));
        s = e;
    }
    for &(s, e) in runs.iter().rev().skip(1) {
        rest[s..e].sort_unstable_by_key(|x| x.f);
    }
    for index in 0..edges.len() {
        let a = edges[index];
        let af = a.f as usize;
        let (n_a, ends_a) = edge_of(&reps[3 * af..3 * af + 3], a.i0, a.i1);
        if tris[af].neighbours[n_a] != NONE {
            continue;
        }
        let found = edges[index + 1..]
            .iter()
            .take_while(|b| (a.i0, a.i1) == (b.i0, b.i1))
            .find_map(|b| {
                let bf = b.f as usize;
                let (n_b, (i1_b, i0_b)) = edge_of(&reps[3 * bf..3 * bf + 3], b.i0, b.i1);
                (ends_a == (i0_b, i1_b) && tris[bf].neighbours[n_b] == NONE).then_some((bf, n_b))
            });
        if let Some((bf, n_b)) = found {
            tris[af].neighbours[n_a] = bf as u32;
            tris[bf].neighbours[n_b] = a.f;
        }
    }
}

/// A group: the triangles around one welded vertex reached through shared edges with one
/// orientation.
struct Group {
    rep: usize,
    preserving: bool,
    /// Its triangles: `faces[start..end]` of [`build_groups`]'s pool.
    start: usize,
    end: usize,
}

/// The reference's groups, in its order: for every corner of every good triangle not yet in a
/// group (a UV-degenerate triangle starts none), a group grown depth-first through the
/// neighbours across the corner's two edges.
fn build_groups(tris: &mut [Tri], reps: &[usize]) -> (Vec<(usize, Group)>, Vec<u32>) {
    let mut groups = Vec::new();
    let mut faces: Vec<u32> = Vec::new();
    let mut stack: Vec<u32> = Vec::new();
    for f in 0..tris.len() {
        for i in 0..3 {
            if tris[f].any || tris[f].groups[i] != NONE {
                continue;
            }
            let id = groups.len() as u32;
            let rep = reps[3 * f + i];
            let mut group = Group {
                rep,
                preserving: tris[f].preserving,
                start: faces.len(),
                end: 0,
            };
            faces.push(f as u32);
            tris[f].groups[i] = id;
            let nb = tris[f].neighbours;
            stack.clear();
            stack.extend([nb[i], nb[(i + 2) % 3]].into_iter().filter(|&n| n != NONE));
            while let Some(t) = stack.pop() {
                let t = t as usize;
                let k = (0..3)
                    .find(|&k| reps[3 * t + k] == rep)
                    .expect("a neighbour across an edge of the vertex has it");
                let tri = &mut tris[t];
                if tri.groups[k] != NONE {
                    continue;
                }
                if tri.any && tri.groups.iter().all(|&g| g == NONE) {
                    // The first group to reach a UV-degenerate triangle gives it its
                    // orientation (the reference's one order dependency).
                    tri.preserving = group.preserving;
                }
                if tri.preserving != group.preserving {
                    continue;
                }
                faces.push(t as u32);
                tri.groups[k] = id;
                let nb = tri.neighbours;
                stack.extend([nb[k], nb[(k + 2) % 3]].into_iter().filter(|&n| n != NONE));
            }
            group.end = faces.len();
            groups.push((id as usize, group));
        }
    }
    (groups, faces)
}

/// Buffers [`group_tangents`] reuses from group to group.
#[derive(Default)]
struct Scratch {
    projected: Vec<(V3, V3)>,
    members: Vec<u32>,
    /// Every subgroup's members, one after another.
    pool: Vec<u32>,
    /// Per subgroup: its members' range in `pool`, and its tangent.
    subgroups: Vec<(usize, usize, V3)>,
}

/// The frame of every corner of `group` (its triangles' corners at its vertex): each
/// triangle's subgroup (the group's triangles whose projected frames are not opposite its
/// own), its frame the angle-weighted mean of theirs, in ascending triangle order.
fn group_tangents(
    mesh: &Corners,
    tris: &[Tri],
    reps: &[usize],
    (id, group, faces): (usize, &Group, &[u32]),
    scratch: &mut Scratch,
    out: &mut Vec<(usize, [f32; 4])>,
) {
    let rep_corner = 3 * (group.rep >> 2) + (group.rep & 3);
    let n = V3::new(mesh.normal(rep_corner));
    // Each member's projected frame, once.
    let Scratch {
        projected,
        members,
        pool,
        subgroups,
    } = scratch;
    projected.clear();
    projected.extend(faces.iter().map(|&f| {
        let b = &tris[f as usize];
        (
            b.s.project(n).normalized_or_zero(),
            b.t.project(n).normalized_or_zero(),
        )
    }));
    pool.clear();
    subgroups.clear();
    let sign = if group.preserving { 1.0 } else { -1.0 };
    let corner_of = |a: &Tri| {
        let k = (0..3)
            .find(|&k| a.groups[k] == id as u32)
            .expect("the triangle is in the group");
        3 * a.face + k
    };
    // Usually every pair of members agrees (no two frames opposite): then every member's
    // subgroup is the whole group, evaluated once. (The test is symmetric: a dot product is
    // the same either way round.)
    let agree = |j: usize, k: usize| {
        let (a, b) = (&tris[faces[j] as usize], &tris[faces[k] as usize]);
        a.any
            || b.any
            || a.face == b.face
            || (projected[j].0.dot(projected[k].0) > -1.0
                && projected[j].1.dot(projected[k].1) > -1.0)
    };
    if (0..faces.len()).all(|j| (j..faces.len()).all(|k| agree(j, k))) {
        members.clear();
        members.extend_from_slice(faces);
        members.sort_unstable();
        let s = evaluate(mesh, tris, reps, members, group.rep, n);
        for &f in faces {
            out.push((corner_of(&tris[f as usize]), [s.x, s.y, s.z, sign]));
        }
        return;
    }
    for (j, &f) in faces.iter().enumerate() {
        let a = &tris[f as usize];
        let (s_a, t_a) = projected[j];
        members.clear();
        members.extend(
            (faces.iter().zip(projected.iter()))
                .filter(|(&g, (s_b, t_b))| {
                    let b = &tris[g as usize];
                    a.any
                        || b.any
                        || a.face == b.face
                        || (s_a.dot(*s_b) > -1.0 && t_a.dot(*t_b) > -1.0)
                })
                .map(|(&g, _)| g),
        );
        members.sort_unstable();
        let found = subgroups
            .iter()
            .find(|(s, e, _)| pool[*s..*e] == members[..])
            .map(|g| g.2);
        let s = match found {
            Some(s) => s,
            None => {
                let s = evaluate(mesh, tris, reps, members, group.rep, n);
                let start = pool.len();
                pool.extend_from_slice(members);
                subgroups.push((start, pool.len(), s));
                s
            }
        };
        out.push((corner_of(a), [s.x, s.y, s.z, sign]));
    }
}

/// The angle-weighted mean of the members' frames at vertex `rep` (the tangent; the reference
/// also averages the bitangent and the magnitudes, which the tangent does not depend on).
fn evaluate(
    mesh: &Corners,
    tris: &[Tri],
    reps: &[usize],
    members: &[u32],
    rep: usize,
    n: V3,
) -> V3 {
    let mut s = V3::default();
    for &f in members {
        let tri = &tris[f as usize];
        if tri.any {
            continue;
        }
        let f = f as usize;
        let i = (0..3)
            .find(|&i| reps[3 * f + i] == rep)
            .expect("a member has the vertex");
        // (The welded representatives' positions, as the reference reads them: equal to the
        // corners' own but for the sign of a zero.)
        let corner = |k: usize| V3::new(mesh.position_of(reps[3 * f + (i + k) % 3]));
        let (next, this, prev) = (corner(1), corner(0), corner(2));
        let v0 = next.sub(this).project(n).normalized_or_zero();
        let v1 = prev.sub(this).project(n).normalized_or_zero();
        let cos = v0.dot(v1).clamp(-1.0, 1.0);
        // In f64, as the reference (and the C code it follows) takes it.
        let angle = (cos as f64).acos() as f32;
        let t = tri.s.project(n).normalized_or_zero();
        s = s.add(t.scale(angle));
    }
    s.normalized_or_zero()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Mesh;

    /// bevy_mikktspace's answer per corner, for the same inputs.
    fn reference(c: &Corners) -> Vec<Tangent> {
        struct G<'a>(&'a Corners<'a>, Vec<Tangent>);
        impl bevy_mikktspace::Geometry for G<'_> {
            fn num_faces(&self) -> usize {
                self.0.indices.len() / 3
            }
            fn num_vertices_of_face(&self, _: usize) -> usize {
                3
            }
            fn position(&self, f: usize, v: usize) -> [f32; 3] {
                self.0.position(3 * f + v)
            }
            fn normal(&self, f: usize, v: usize) -> [f32; 3] {
                self.0.normal(3 * f + v)
            }
            fn tex_coord(&self, f: usize, v: usize) -> [f32; 2] {
                self.0.uv(3 * f + v)
            }
            fn set_tangent(
                &mut self,
                ts: Option<bevy_mikktspace::TangentSpace>,
                f: usize,
                v: usize,
            ) {
                self.1[3 * f + v] = ts.map(|t| t.tangent_encoded());
            }
        }
        let mut g = G(c, vec![None; c.indices.len()]);
        let _ = bevy_mikktspace::generate_tangents(&mut g);
        g.1
    }

    struct Owned {
        indices: Vec<u32>,
        positions: Vec<[f32; 3]>,
        normals: Vec<[f32; 3]>,
        uvs: Vec<[f32; 2]>,
        glam: std::cell::OnceCell<(Vec<glam::Vec3>, Vec<glam::Vec3>, Vec<glam::Vec2>)>,
    }

    impl Owned {
        fn of(m: &Mesh) -> Owned {
            Owned {
                indices: m.indices.clone(),
                positions: m.positions.iter().map(|p| p.to_array()).collect(),
                normals: m.normals.iter().map(|p| p.to_array()).collect(),
                uvs: m.uvs.iter().map(|p| p.to_array()).collect(),
                glam: Default::default(),
            }
        }
        fn corners(&self) -> Corners<'_> {
            let (p, n, uv) = self.glam.get_or_init(|| {
                (
                    self.positions
                        .iter()
                        .map(|&p| glam::Vec3::from(p))
                        .collect(),
                    self.normals.iter().map(|&p| glam::Vec3::from(p)).collect(),
                    self.uvs.iter().map(|&p| glam::Vec2::from(p)).collect(),
                )
            });
            Corners {
                indices: &self.indices,
                positions: p,
                normals: n,
                uvs: uv,
                flip_v: false,
            }
        }
    }

    fn bits(t: &[Tangent]) -> Vec<Option<[u32; 4]>> {
        t.iter().map(|t| t.map(|t| t.map(f32::to_bits))).collect()
    }

    fn check(name: &str, o: &Owned) {
        let c = o.corners();
        let want = bits(&reference(&c));
        let got = bits(&generate(&c));
        let bad: Vec<usize> = (0..want.len()).filter(|&i| want[i] != got[i]).collect();
        assert!(
            bad.is_empty(),
            "{name}: {} of {} corners differ, first {:?}: ours {:?}, bevy {:?}",
            bad.len(),
            want.len(),
            bad.first(),
            bad.first().map(|&i| got[i]),
            bad.first().map(|&i| want[i])
        );
    }

    /// A tiny deterministic generator.
    fn lcg(s: &mut u32) -> f32 {
        *s = s.wrapping_mul(1664525).wrapping_add(1013904223);
        (*s >> 8) as f32 / (1u32 << 24) as f32
    }

    #[test]
    fn our_mikktspace_is_bevy_mikktspace_bit_for_bit() {
        let mut grid = Mesh::grid(12, 7, 1.0);
        grid.mirror_uvs_right_half();
        let mut meshes = vec![
            ("mirrored grid", Owned::of(&grid)),
            ("sphere", Owned::of(&Mesh::sphere(48, 24))),
            ("torus", Owned::of(&Mesh::torus(1.0, 0.3, 40, 20))),
            ("quad", Owned::of(&Mesh::quad())),
            ("cube", Owned::of(&Mesh::cube())),
            (
                "nothing",
                Owned {
                    indices: Vec::new(),
                    positions: Vec::new(),
                    normals: Vec::new(),
                    uvs: Vec::new(),
                    glam: Default::default(),
                },
            ),
            (
                "one degenerate triangle",
                Owned {
                    indices: vec![0, 0, 1],
                    positions: vec![[0.0; 3], [1.0, 0.0, 0.0]],
                    normals: vec![[0.0, 0.0, 1.0]; 2],
                    uvs: vec![[0.0; 2], [1.0, 0.0]],
                    glam: Default::default(),
                },
            ),
        ];
        // A grid with random jitter, welded and unwelded corners, degenerate triangles (two
        // corners at one position), zero-area UVs, duplicated triangles (edges shared by more
        // than two), flipped windings, -0.0 beside 0.0 and a NaN.
        let mut s = 7u32;
        for case in 0..24 {
            let n = 6 + case % 5;
            let mut o = Owned::of(&Mesh::grid(n, n, 1.0));
            for p in &mut o.positions {
                p[1] += 0.1 * lcg(&mut s);
            }
            for uv in &mut o.uvs {
                if lcg(&mut s) < 0.1 {
                    uv[0] = 1.0 - uv[0];
                }
            }
            let tris = o.indices.len() / 3;
            for _ in 0..tris / 4 {
                let t = (lcg(&mut s) * tris as f32) as usize % tris;
                let k = 3 * t;
                match (lcg(&mut s) * 6.0) as u32 {
                    0 => o.indices[k + 1] = o.indices[k],
                    1 => {
                        let i = o.indices[k + 2] as usize;
                        o.uvs[i] = o.uvs[o.indices[k] as usize];
                    }
                    2 => {
                        let tri = [o.indices[k], o.indices[k + 1], o.indices[k + 2]];
                        o.indices.extend(tri);
                    }
                    3 => o.indices.swap(k, k + 1),
                    4 => {
                        let i = o.indices[k] as usize;
                        o.positions.push(o.positions[i]);
                        o.normals.push(o.normals[i]);
                        o.uvs.push(o.uvs[i]);
                        o.indices[k] = (o.positions.len() - 1) as u32;
                    }
                    _ => {
                        let i = o.indices[k] as usize;
                        if o.positions[i][0] == 0.0 {
                            o.positions[i][0] = -0.0;
                        }
                    }
                }
            }
            if case == 5 {
                o.positions[3][2] = f32::NAN;
            }
            if case == 6 {
                o.uvs.iter_mut().for_each(|uv| *uv = [0.5, 0.5]);
            }
            meshes.push(("random grid", o));
        }
        for (i, (name, o)) in meshes.iter().enumerate() {
            check(&format!("{name} {i}"), o);
        }
    }

    /// A random soup of triangles over a few shared vertices: shared and non-manifold edges,
    /// both windings, repeated and degenerate triangles, in random order.
    fn soup(s: &mut u32) -> Owned {
        let verts = 4 + (lcg(s) * 8.0) as usize;
        let mut o = Owned {
            indices: Vec::new(),
            positions: Vec::new(),
            normals: Vec::new(),
            uvs: Vec::new(),
            glam: Default::default(),
        };
        for _ in 0..verts {
            let p = [lcg(s), lcg(s), 0.2 * lcg(s)];
            let n = [0.1 * (lcg(s) - 0.5), 0.1 * (lcg(s) - 0.5), 1.0];
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            o.positions.push(p);
            o.normals.push(n.map(|c| c / l));
            o.uvs.push([p[0], p[1]]);
        }
        for _ in 0..(3 + (lcg(s) * 14.0) as usize) {
            for _ in 0..3 {
                o.indices
                    .push((lcg(s) * verts as f32) as u32 % verts as u32);
            }
        }
        o
    }

    #[test]
    fn random_soups_match_bevy_mikktspace_bit_for_bit() {
        // Thousands of small random meshes, where the reference's edge-sort quirk (the last
        // run of edges left unsorted) and its welding order decide which triangles are
        // neighbours. (With a correct sort in place of the quirk's, soup 112 differs in 4
        // corners: the quirk is exercised here, not only survived.)
        let mut s = 12345u32;
        for i in 0..20_000 {
            let o = soup(&mut s);
            check(&format!("soup {i}"), &o);
        }
    }
}
