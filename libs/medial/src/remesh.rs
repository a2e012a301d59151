//! Isotropic remeshing of a surface patch to a target edge length (split long edges,
//! collapse short ones, flip for valence and then for angles, tangential relaxation),
//! with every vertex kept on the surface and boundary vertices on their boundary curve
//! through a [`Projector`]. Boundary vertices carry curve bits; a vertex on two curves
//! (a corner) never moves. Sequential and in a fixed order, so the result is deterministic.

use nalgebra::{Point3, Vector3};

/// Where the remeshed vertices must lie.
pub(crate) trait Projector: Sync {
    /// The nearest surface point (or a close, consistent projection).
    fn surface(&self, p: &Point3<f64>) -> Point3<f64>;
    /// The nearest point on the boundary curve with bit(s) `curve`.
    fn curve(&self, p: &Point3<f64>, curve: u8) -> Point3<f64>;
}

pub(crate) struct Remesher<'a, P: Projector> {
    pub pos: Vec<Point3<f64>>,
    /// 0 interior; boundary curve bits otherwise (two bits: a fixed corner).
    pub mask: Vec<u8>,
    tris: Vec<[u32; 3]>,
    alive: Vec<bool>,
    vtris: Vec<Vec<u32>>,
    proj: &'a P,
    target: f64,
}

fn is_corner(m: u8) -> bool {
    m.count_ones() >= 2
}

fn angles(a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>) -> [f64; 3] {
    let ang = |p: &Point3<f64>, q: &Point3<f64>, r: &Point3<f64>| {
        let (u, v) = (q - p, r - p);
        u.angle(&v)
    };
    [ang(a, b, c), ang(b, c, a), ang(c, a, b)]
}

fn normal(a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>) -> Vector3<f64> {
    (b - a).cross(&(c - a))
}

impl<'a, P: Projector> Remesher<'a, P> {
    pub fn new(pos: Vec<Point3<f64>>, mask: Vec<u8>, tris: Vec<[u32; 3]>, proj: &'a P, target: f64) -> Self {
        let mut vtris = vec![Vec::new(); pos.len()];
        for (t, tri) in tris.iter().enumerate() {
            for &v in tri {
                vtris[v as usize].push(t as u32);
            }
        }
        let alive = vec![true; tris.len()];
        Remesher { pos, mask, tris, alive, vtris, proj, target }
    }

    fn add_tri(&mut self, tri: [u32; 3]) {
        let t = self.tris.len() as u32;
        self.tris.push(tri);
        self.alive.push(true);
        for &v in &tri {
            self.vtris[v as usize].push(t);
        }
    }

    fn remove_tri(&mut self, t: u32) {
        self.alive[t as usize] = false;
        for &v in &self.tris[t as usize] {
            self.vtris[v as usize].retain(|&x| x != t);
        }
    }

    fn set_tri(&mut self, t: u32, tri: [u32; 3]) {
        self.remove_tri(t);
        self.alive[t as usize] = true;
        self.tris[t as usize] = tri;
        for &v in &tri {
            self.vtris[v as usize].push(t);
        }
    }

    fn edge_tris(&self, a: u32, b: u32) -> Vec<u32> {
        self.vtris[a as usize].iter().copied().filter(|&t| self.tris[t as usize].contains(&b)).collect()
    }

    fn neighbours(&self, v: u32) -> Vec<u32> {
        let mut n: Vec<u32> =
            self.vtris[v as usize].iter().flat_map(|&t| self.tris[t as usize]).filter(|&w| w != v).collect();
        n.sort_unstable();
        n.dedup();
        n
    }

    fn edges(&self) -> Vec<[u32; 2]> {
        let mut e: Vec<[u32; 2]> = self
            .tris
            .iter()
            .zip(&self.alive)
            .filter(|(_, &a)| a)
            .flat_map(|(t, _)| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        e.sort_unstable();
        e.dedup();
        e
    }

    fn len(&self, a: u32, b: u32) -> f64 {
        (self.pos[a as usize] - self.pos[b as usize]).norm()
    }

    /// The triangle rotated so that it starts with the directed edge a→b or b→a; returns
    /// (first, second, opposite).
    fn rotated(&self, t: u32, a: u32, b: u32) -> [u32; 3] {
        let tri = self.tris[t as usize];
        for k in 0..3 {
            let (x, y) = (tri[k], tri[(k + 1) % 3]);
            if (x == a && y == b) || (x == b && y == a) {
                return [x, y, tri[(k + 2) % 3]];
            }
        }
        tri
    }

    fn split_long(&mut self) -> usize {
        let limit = 4.0 / 3.0 * self.target;
        let mut edges: Vec<([u32; 2], f64)> =
            self.edges().into_iter().map(|e| (e, self.len(e[0], e[1]))).filter(|(_, l)| *l > limit).collect();
        edges.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
        let mut count = 0;
        for ([a, b], _) in edges {
            let ts = self.edge_tris(a, b);
            if ts.is_empty() || self.len(a, b) <= limit {
                continue;
            }
            let mid = Point3::from((self.pos[a as usize].coords + self.pos[b as usize].coords) * 0.5);
            let (mask, p) = if ts.len() == 1 {
                let m = self.mask[a as usize] & self.mask[b as usize];
                if m == 0 {
                    continue;
                }
                (m, self.proj.curve(&mid, m))
            } else {
                (0, self.proj.surface(&mid))
            };
            let m = self.pos.len() as u32;
            self.pos.push(p);
            self.mask.push(mask);
            self.vtris.push(Vec::new());
            for t in ts {
                let [x, y, z] = self.rotated(t, a, b);
                self.set_tri(t, [x, m, z]);
                self.add_tri([m, y, z]);
            }
            count += 1;
        }
        count
    }

    /// Whether moving vertices `moved` (all to `p`) keeps every remaining triangle
    /// (those not in `dropped`) unflipped and not degenerate.
    fn keeps_orientation(&self, moved: &[u32], p: &Point3<f64>, dropped: &[u32]) -> bool {
        for &v in moved {
            for &t in &self.vtris[v as usize] {
                if dropped.contains(&t) {
                    continue;
                }
                let tri = self.tris[t as usize];
                let old = tri.map(|w| self.pos[w as usize]);
                let new = tri.map(|w| if moved.contains(&w) { *p } else { self.pos[w as usize] });
                let (n0, n1) = (normal(&old[0], &old[1], &old[2]), normal(&new[0], &new[1], &new[2]));
                if n1.norm() < 1e-12 || n0.normalize().dot(&n1.normalize()) < 0.5 {
                    return false;
                }
            }
        }
        true
    }

    fn collapse_short(&mut self) -> usize {
        let (low, high) = (0.8 * self.target, 4.0 / 3.0 * self.target);
        let mut edges: Vec<([u32; 2], f64)> = self
            .edges()
            .into_iter()
            .map(|e| (e, self.len(e[0], e[1])))
            .filter(|(e, l)| *l < low || self.is_ear_edge(e[0], e[1]))
            .collect();
        edges.sort_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)));
        let mut count = 0;
        for ([a, b], _) in edges {
            let ts = self.edge_tris(a, b);
            if ts.is_empty() || (self.len(a, b) >= low && !self.is_ear_edge(a, b)) {
                continue;
            }
            let Some((remove, keep, p)) = self.collapse_plan(a, b, ts.len() == 1) else { continue };
            // Link condition: the common neighbours are exactly the opposite corners.
            let common: Vec<u32> =
                self.neighbours(remove).into_iter().filter(|w| self.neighbours(keep).contains(w)).collect();
            if common.len() != ts.len() {
                continue;
            }
            let far =
                self.neighbours(remove).into_iter().chain(self.neighbours(keep)).filter(|&w| w != remove && w != keep);
            if far.map(|w| (self.pos[w as usize] - p).norm()).any(|l| l > high) {
                continue;
            }
            if !self.keeps_orientation(&[remove, keep], &p, &ts) {
                continue;
            }
            for &t in &ts {
                self.remove_tri(t);
            }
            for t in self.vtris[remove as usize].clone() {
                let tri = self.tris[t as usize].map(|w| if w == remove { keep } else { w });
                self.set_tri(t, tri);
            }
            self.pos[keep as usize] = p;
            count += 1;
        }
        count
    }

    /// A boundary edge to a non-corner boundary vertex in only one triangle whose
    /// boundary angle is nearly straight: that triangle is a sliver along the boundary
    /// which no flip can reach, so the vertex is collapsed whatever the edge length.
    fn is_ear_edge(&self, a: u32, b: u32) -> bool {
        [(a, b), (b, a)].iter().any(|&(v, w)| {
            let m = self.mask[v as usize];
            if m == 0 || is_corner(m) || self.vtris[v as usize].len() != 1 || self.mask[w as usize] & m == 0 {
                return false;
            }
            let tri = self.tris[self.vtris[v as usize][0] as usize];
            let others: Vec<u32> = tri.iter().copied().filter(|&u| u != v).collect();
            let (p, q, r) = (self.pos[v as usize], self.pos[others[0] as usize], self.pos[others[1] as usize]);
            (q - p).angle(&(r - p)) > 160f64.to_radians()
        })
    }

    /// Which vertex goes, which stays and where the survivor sits; None if forbidden.
    fn collapse_plan(&self, a: u32, b: u32, boundary_edge: bool) -> Option<(u32, u32, Point3<f64>)> {
        let (ma, mb) = (self.mask[a as usize], self.mask[b as usize]);
        let mid = Point3::from((self.pos[a as usize].coords + self.pos[b as usize].coords) * 0.5);
        match (ma, mb) {
            (0, 0) => Some((a, b, self.proj.surface(&mid))),
            (0, _) => Some((a, b, self.pos[b as usize])),
            (_, 0) => Some((b, a, self.pos[a as usize])),
            _ if !boundary_edge || ma & mb == 0 => None,
            _ if is_corner(ma) && is_corner(mb) => None,
            _ if is_corner(ma) => Some((b, a, self.pos[a as usize])),
            _ if is_corner(mb) => Some((a, b, self.pos[b as usize])),
            _ => Some((a, b, self.proj.curve(&mid, ma & mb))),
        }
    }

    fn valence_target(&self, v: u32) -> i64 {
        match self.mask[v as usize] {
            0 => 6,
            m if is_corner(m) => 3,
            _ => 4,
        }
    }

    fn flip_edges(&mut self, by_angle: bool) -> usize {
        let mut count = 0;
        for [a, b] in self.edges() {
            let ts = self.edge_tris(a, b);
            if ts.len() != 2 {
                continue;
            }
            let [x, y, c] = self.rotated(ts[0], a, b);
            let [_, _, d] = self.rotated(ts[1], a, b);
            if c == d || self.neighbours(c).contains(&d) {
                continue;
            }
            let p = |v: u32| self.pos[v as usize];
            let min_old =
                angles(&p(x), &p(y), &p(c)).into_iter().chain(angles(&p(y), &p(x), &p(d))).fold(f64::MAX, f64::min);
            let min_new =
                angles(&p(x), &p(d), &p(c)).into_iter().chain(angles(&p(d), &p(y), &p(c))).fold(f64::MAX, f64::min);
            // New triangles (x, d, c) and (d, y, c) keep the orientation of (x, y, c). A
            // sliver's own normal is meaningless, so then the new pair must agree with
            // each other and with the surface normal at the edge instead.
            let (m1, m2) = (normal(&p(x), &p(d), &p(c)), normal(&p(d), &p(y), &p(c)));
            if m1.norm() < 1e-14 || m2.norm() < 1e-14 {
                continue;
            }
            let reference = if min_old < 10f64.to_radians() {
                (self.vertex_normal(x) + self.vertex_normal(y)).try_normalize(1e-12)
            } else {
                let (n1, n2) = (normal(&p(x), &p(y), &p(c)), normal(&p(y), &p(x), &p(d)));
                if n1.norm() < 1e-14 || n2.norm() < 1e-14 || n1.normalize().dot(&n2.normalize()) < 0.8 {
                    continue;
                }
                n1.try_normalize(1e-12)
            };
            let Some(reference) = reference else { continue };
            if m1.normalize().dot(&reference) < 0.5 || m2.normalize().dot(&reference) < 0.5 {
                continue;
            }
            let better = if by_angle {
                min_new > min_old + 1e-9
            } else {
                let val = |v: u32| self.neighbours(v).len() as i64;
                let dev = |v: u32, delta: i64| (val(v) + delta - self.valence_target(v)).abs();
                let before = dev(x, 0) + dev(y, 0) + dev(c, 0) + dev(d, 0);
                let after = dev(x, -1) + dev(y, -1) + dev(c, 1) + dev(d, 1);
                after < before && min_new > 0.5 * min_old
            };
            if better {
                self.set_tri(ts[0], [x, d, c]);
                self.set_tri(ts[1], [d, y, c]);
                count += 1;
            }
        }
        count
    }

    fn vertex_normal(&self, v: u32) -> Vector3<f64> {
        let n = self.vtris[v as usize].iter().fold(Vector3::zeros(), |s, &t| {
            let [a, b, c] = self.tris[t as usize].map(|w| self.pos[w as usize]);
            s + normal(&a, &b, &c)
        });
        n.try_normalize(1e-300).unwrap_or_else(Vector3::zeros)
    }

    /// Tangential relaxation toward the neighbours' centroid (boundary vertices along their
    /// curve, corners fixed), then projection; moves that would flip a triangle are undone.
    fn relax(&mut self) {
        let n = self.pos.len();
        let mut targets: Vec<Option<Point3<f64>>> = vec![None; n];
        for (v, target) in targets.iter_mut().enumerate() {
            let v32 = v as u32;
            if self.vtris[v].is_empty() || is_corner(self.mask[v]) {
                continue;
            }
            let nb = self.neighbours(v32);
            let p = self.pos[v];
            if self.mask[v] == 0 {
                let c = nb.iter().fold(Vector3::zeros(), |s, &w| s + self.pos[w as usize].coords) / nb.len() as f64;
                let nrm = self.vertex_normal(v32);
                let d = c - p.coords;
                *target = Some(self.proj.surface(&(p + (d - nrm * nrm.dot(&d)))));
            } else {
                let along: Vec<u32> = nb.iter().copied().filter(|&w| self.edge_tris(v32, w).len() == 1).collect();
                if along.len() != 2 {
                    continue;
                }
                let c = (self.pos[along[0] as usize].coords + self.pos[along[1] as usize].coords) * 0.5;
                *target = Some(self.proj.curve(&Point3::from(c), self.mask[v]));
            }
        }
        for (v, target) in targets.into_iter().enumerate() {
            if let Some(t) = target {
                if self.keeps_orientation(&[v as u32], &t, &[]) {
                    self.pos[v] = t;
                }
            }
        }
    }

    /// Remeshes in `iterations` rounds, then polishes angles.
    pub fn run(&mut self, iterations: usize) {
        for _ in 0..iterations {
            self.split_long();
            self.collapse_short();
            self.flip_edges(false);
            for _ in 0..2 {
                self.relax();
            }
        }
        for _ in 0..4 {
            self.flip_edges(true);
            self.relax();
        }
        self.flip_edges(true);
    }

    /// The live vertices and triangles, renumbered in order of first use.
    pub fn finish(self) -> (Vec<Point3<f64>>, Vec<[u32; 3]>, Vec<u8>) {
        let mut map = vec![u32::MAX; self.pos.len()];
        let (mut pos, mut mask, mut tris) = (Vec::new(), Vec::new(), Vec::new());
        for (t, tri) in self.tris.iter().enumerate() {
            if !self.alive[t] {
                continue;
            }
            let mut out = [0u32; 3];
            for (k, &v) in tri.iter().enumerate() {
                if map[v as usize] == u32::MAX {
                    map[v as usize] = pos.len() as u32;
                    pos.push(self.pos[v as usize]);
                    mask.push(self.mask[v as usize]);
                }
                out[k] = map[v as usize];
            }
            tris.push(out);
        }
        (pos, tris, mask)
    }
}
