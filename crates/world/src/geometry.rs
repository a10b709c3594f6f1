//! Plane geometry in metres: vectors, simple polygons and oriented rectangles (vessel hulls).

use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul, Neg, Sub};

/// A point or vector in the world frame (x east, y north), metres.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vec2 {
    pub x: f64,
    pub y: f64,
}

impl Vec2 {
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
    /// Unit vector at angle `rad` counter-clockwise from +x.
    pub fn from_angle(rad: f64) -> Self {
        let (s, c) = rad.sin_cos();
        Self { x: c, y: s }
    }
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }
    /// z-component of the 3-D cross product: positive when `o` is counter-clockwise of `self`.
    pub fn cross(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }
    pub fn norm_sq(self) -> f64 {
        self.dot(self)
    }
    pub fn distance(self, o: Vec2) -> f64 {
        (self - o).norm()
    }
    /// Rotated 90° counter-clockwise.
    pub fn perp(self) -> Vec2 {
        Vec2::new(-self.y, self.x)
    }
    pub fn angle(self) -> f64 {
        self.y.atan2(self.x)
    }
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
    pub fn lerp(self, o: Vec2, t: f64) -> Vec2 {
        self + (o - self) * t
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}
impl Sub for Vec2 {
    type Output = Vec2;
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}
impl Mul<f64> for Vec2 {
    type Output = Vec2;
    fn mul(self, s: f64) -> Vec2 {
        Vec2::new(self.x * s, self.y * s)
    }
}
impl Neg for Vec2 {
    type Output = Vec2;
    fn neg(self) -> Vec2 {
        Vec2::new(-self.x, -self.y)
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut w = a.rem_euclid(two_pi);
    if w > std::f64::consts::PI {
        w -= two_pi;
    }
    w
}

/// Axis-aligned rectangle `[min, max]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    pub min: Vec2,
    pub max: Vec2,
}

impl Aabb {
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }
    pub fn width(&self) -> f64 {
        self.max.x - self.min.x
    }
    pub fn height(&self) -> f64 {
        self.max.y - self.min.y
    }
    pub fn center(&self) -> Vec2 {
        (self.min + self.max) * 0.5
    }
}

/// A simple polygon, stored as an open ring (the closing vertex is not repeated).
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    pub points: Vec<Vec2>,
}

/// Why a ring is not a valid simple polygon.
#[derive(Clone, Debug, PartialEq)]
pub enum PolygonProblem {
    /// The last point does not repeat the first.
    Open,
    /// Fewer than 3 distinct vertices.
    TooFewVertices(usize),
    /// Edges `a` and `b` (0-based, edge i runs from vertex i to i+1) cross.
    SelfIntersecting { a: usize, b: usize },
    /// Zero enclosed area.
    Degenerate,
    /// A coordinate is NaN or infinite.
    NonFinite,
}

impl std::fmt::Display for PolygonProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PolygonProblem::Open => {
                write!(f, "polygon is open: the last point must repeat the first")
            }
            PolygonProblem::TooFewVertices(n) => {
                write!(f, "polygon has {n} distinct vertices, needs at least 3")
            }
            PolygonProblem::SelfIntersecting { a, b } => {
                write!(f, "polygon is self-intersecting: edges {a} and {b} cross")
            }
            PolygonProblem::Degenerate => write!(f, "polygon has zero area"),
            PolygonProblem::NonFinite => write!(f, "polygon has a non-finite coordinate"),
        }
    }
}

impl Polygon {
    /// Builds a polygon from a closed ring (last point == first), checking that it is simple.
    pub fn from_closed_ring(ring: &[[f64; 2]]) -> Result<Polygon, PolygonProblem> {
        if ring.iter().flatten().any(|v| !v.is_finite()) {
            return Err(PolygonProblem::NonFinite);
        }
        if ring.len() < 2 || ring.first() != ring.last() {
            return Err(PolygonProblem::Open);
        }
        let mut points: Vec<Vec2> = Vec::with_capacity(ring.len() - 1);
        for p in &ring[..ring.len() - 1] {
            let v = Vec2::new(p[0], p[1]);
            if points.last() != Some(&v) {
                points.push(v);
            }
        }
        if points.len() > 1 && points.first() == points.last() {
            points.pop();
        }
        if points.len() < 3 {
            return Err(PolygonProblem::TooFewVertices(points.len()));
        }
        let poly = Polygon { points };
        if let Some((a, b)) = poly.first_self_intersection() {
            return Err(PolygonProblem::SelfIntersecting { a, b });
        }
        if poly.signed_area().abs() < 1e-12 {
            return Err(PolygonProblem::Degenerate);
        }
        Ok(poly)
    }

    /// A rectangle polygon (counter-clockwise).
    pub fn rect(min: Vec2, max: Vec2) -> Polygon {
        Polygon {
            points: vec![min, Vec2::new(max.x, min.y), max, Vec2::new(min.x, max.y)],
        }
    }

    pub fn edges(&self) -> impl Iterator<Item = (Vec2, Vec2)> + '_ {
        let n = self.points.len();
        (0..n).map(move |i| (self.points[i], self.points[(i + 1) % n]))
    }

    /// Shoelace area, positive when counter-clockwise.
    pub fn signed_area(&self) -> f64 {
        self.edges().map(|(a, b)| a.cross(b)).sum::<f64>() * 0.5
    }

    pub fn bbox(&self) -> Aabb {
        let mut min = Vec2::new(f64::INFINITY, f64::INFINITY);
        let mut max = Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for p in &self.points {
            min.x = min.x.min(p.x);
            min.y = min.y.min(p.y);
            max.x = max.x.max(p.x);
            max.y = max.y.max(p.y);
        }
        Aabb { min, max }
    }

    /// Even-odd point-in-polygon test (points exactly on an edge may go either way).
    pub fn contains(&self, p: Vec2) -> bool {
        let mut inside = false;
        for (a, b) in self.edges() {
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if p.x < x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// x-coordinates where the horizontal line at `y` crosses the boundary (unsorted).
    pub fn scanline_crossings(&self, y: f64, out: &mut Vec<f64>) {
        for (a, b) in self.edges() {
            if (a.y > y) != (b.y > y) {
                out.push(a.x + (y - a.y) / (b.y - a.y) * (b.x - a.x));
            }
        }
    }

    /// Distance from `p` to the polygon's boundary.
    pub fn boundary_distance(&self, p: Vec2) -> f64 {
        self.edges()
            .map(|(a, b)| point_segment_distance(p, a, b))
            .fold(f64::INFINITY, f64::min)
    }

    fn first_self_intersection(&self) -> Option<(usize, usize)> {
        let n = self.points.len();
        for i in 0..n {
            let (a1, a2) = (self.points[i], self.points[(i + 1) % n]);
            for j in (i + 1)..n {
                // Adjacent edges share a vertex by construction.
                if j == i + 1 || (i == 0 && j == n - 1) {
                    continue;
                }
                let (b1, b2) = (self.points[j], self.points[(j + 1) % n]);
                if segments_intersect(a1, a2, b1, b2) {
                    return Some((i, j));
                }
            }
        }
        None
    }
}

/// Where on segment `ab` the point nearest to `p` lies, as the fraction `t ∈ [0, 1]` of the way
/// from `a` to `b` (0 for a segment of no length).
pub fn segment_param(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_sq();
    if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Distance from point `p` to segment `ab`.
pub fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    p.distance(a + (b - a) * segment_param(p, a, b))
}

/// Whether the closed segments `p1p2` and `q1q2` share a point.
pub fn segments_intersect(p1: Vec2, p2: Vec2, q1: Vec2, q2: Vec2) -> bool {
    fn orient(a: Vec2, b: Vec2, c: Vec2) -> f64 {
        (b - a).cross(c - a)
    }
    fn on_segment(a: Vec2, b: Vec2, p: Vec2) -> bool {
        p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
    }
    let d1 = orient(q1, q2, p1);
    let d2 = orient(q1, q2, p2);
    let d3 = orient(p1, p2, q1);
    let d4 = orient(p1, p2, q2);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(q1, q2, p1))
        || (d2 == 0.0 && on_segment(q1, q2, p2))
        || (d3 == 0.0 && on_segment(p1, p2, q1))
        || (d4 == 0.0 && on_segment(p1, p2, q2))
}

/// A rectangle of half-length `half_length` along `heading` and half-width `half_beam` across it:
/// a vessel's hull footprint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedRect {
    pub center: Vec2,
    /// Heading of the long axis, radians counter-clockwise from +x.
    pub heading: f64,
    pub half_length: f64,
    pub half_beam: f64,
}

impl OrientedRect {
    /// The same rectangle `margin` larger on every side.
    pub fn grown(&self, margin: f64) -> OrientedRect {
        OrientedRect {
            half_length: self.half_length + margin,
            half_beam: self.half_beam + margin,
            ..*self
        }
    }

    /// Unit vectors along (bow) and across (port) the hull.
    pub fn axes(&self) -> (Vec2, Vec2) {
        let fwd = Vec2::from_angle(self.heading);
        (fwd, fwd.perp())
    }

    /// Corners counter-clockwise, starting at the starboard bow.
    pub fn corners(&self) -> [Vec2; 4] {
        let (f, l) = self.axes();
        let a = f * self.half_length;
        let b = l * self.half_beam;
        [
            self.center + a - b,
            self.center + a + b,
            self.center - a + b,
            self.center - a - b,
        ]
    }

    pub fn contains(&self, p: Vec2) -> bool {
        let (f, l) = self.axes();
        let d = p - self.center;
        d.dot(f).abs() <= self.half_length && d.dot(l).abs() <= self.half_beam
    }

    /// Separating-axis test: whether the two rectangles overlap (touching counts).
    pub fn overlaps(&self, other: &OrientedRect) -> bool {
        let (f1, l1) = self.axes();
        let (f2, l2) = other.axes();
        let d = other.center - self.center;
        for axis in [f1, l1, f2, l2] {
            let r1 = self.half_length * f1.dot(axis).abs() + self.half_beam * l1.dot(axis).abs();
            let r2 = other.half_length * f2.dot(axis).abs() + other.half_beam * l2.dot(axis).abs();
            if d.dot(axis).abs() > r1 + r2 {
                return false;
            }
        }
        true
    }

    /// The gap between the two rectangles, m: 0 when they overlap (or touch), else the shortest
    /// distance between their boundaries (corner to edge, both ways, for convex shapes).
    pub fn gap(&self, other: &OrientedRect) -> f64 {
        if self.overlaps(other) {
            return 0.0;
        }
        let (a, b) = (self.corners(), other.corners());
        let mut best = f64::INFINITY;
        for (pts, edges) in [(&a, &b), (&b, &a)] {
            for p in pts.iter() {
                for k in 0..4 {
                    best = best.min(point_segment_distance(*p, edges[k], edges[(k + 1) % 4]));
                }
            }
        }
        best
    }

    /// Radius of the circumscribed circle.
    pub fn circumradius(&self) -> f64 {
        self.half_length.hypot(self.half_beam)
    }

    /// Points covering the rectangle on a grid no coarser than `spacing` (edges included).
    pub fn sample_points(&self, spacing: f64, out: &mut Vec<Vec2>) {
        let (f, l) = self.axes();
        let nl = ((2.0 * self.half_length / spacing).ceil() as usize).max(1);
        let nb = ((2.0 * self.half_beam / spacing).ceil() as usize).max(1);
        for i in 0..=nl {
            let a = -self.half_length + 2.0 * self.half_length * i as f64 / nl as f64;
            for j in 0..=nb {
                let b = -self.half_beam + 2.0 * self.half_beam * j as f64 / nb as f64;
                out.push(self.center + f * a + l * b);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
        assert!((wrap_angle(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }

    #[test]
    fn gap_between_hulls() {
        let r = |x: f64, y: f64, h: f64| OrientedRect {
            center: Vec2::new(x, y),
            heading: h,
            half_length: 2.0,
            half_beam: 1.0,
        };
        // Side by side, 3 m between centres: 1 m between the beams.
        assert!((r(0.0, 0.0, 0.0).gap(&r(0.0, 3.0, 0.0)) - 1.0).abs() < 1e-12);
        // Bow to stern, 5 m apart: 1 m.
        assert!((r(0.0, 0.0, 0.0).gap(&r(5.0, 0.0, 0.0)) - 1.0).abs() < 1e-12);
        // Overlapping: 0.
        assert_eq!(r(0.0, 0.0, 0.0).gap(&r(1.0, 1.0, 0.7)), 0.0);
        // Crossed at right angles, a corner of neither inside the other: symmetric.
        let (a, b) = (r(0.0, 0.0, 0.0), r(4.0, 4.0, std::f64::consts::FRAC_PI_2));
        assert!((a.gap(&b) - b.gap(&a)).abs() < 1e-12);
        // Corner (2, 1) to corner (3, 2).
        assert!(
            (a.gap(&b) - std::f64::consts::SQRT_2).abs() < 1e-12,
            "{}",
            a.gap(&b)
        );
    }

    #[test]
    fn polygon_validation() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]];
        let p = Polygon::from_closed_ring(&sq).unwrap();
        assert!((p.signed_area() - 1.0).abs() < 1e-12);
        assert!(p.contains(Vec2::new(0.5, 0.5)));
        assert!(!p.contains(Vec2::new(1.5, 0.5)));
        assert_eq!(
            Polygon::from_closed_ring(&sq[..4]),
            Err(PolygonProblem::Open)
        );
        let bowtie = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]];
        assert!(matches!(
            Polygon::from_closed_ring(&bowtie),
            Err(PolygonProblem::SelfIntersecting { .. })
        ));
        let line = [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]];
        assert!(matches!(
            Polygon::from_closed_ring(&line),
            Err(PolygonProblem::TooFewVertices(2))
        ));
    }

    #[test]
    fn rect_overlap_sat() {
        let a = OrientedRect {
            center: Vec2::ZERO,
            heading: 0.0,
            half_length: 2.0,
            half_beam: 1.0,
        };
        let mut b = a;
        b.center = Vec2::new(4.1, 0.0);
        assert!(!a.overlaps(&b));
        b.center = Vec2::new(3.9, 0.0);
        assert!(a.overlaps(&b));
        // Rotated 90°: b's half-beam now lies along x.
        b.heading = std::f64::consts::FRAC_PI_2;
        b.center = Vec2::new(2.9, 0.0);
        assert!(a.overlaps(&b));
        b.center = Vec2::new(3.1, 0.0);
        assert!(!a.overlaps(&b));
        b.center = Vec2::new(3.0 + 0.01, 2.5);
        assert!(!a.overlaps(&b));
        assert!(a.contains(Vec2::new(1.9, 0.9)));
        assert!(!a.contains(Vec2::new(1.9, 1.1)));
    }
}
