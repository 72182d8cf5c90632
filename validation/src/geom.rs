//! Small geometry helpers on recorded data (projection onto the centreline polyline).

use crate::trace::TubeGeometry;

/// Vector helpers on `[f64; 3]`.
#[must_use]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// Dot product.
#[must_use]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// Euclidean norm.
#[must_use]
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Nearest point of the centreline to `x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Foot {
    /// Arc length of the foot point [m].
    pub s: f64,
    /// Distance from the centreline [m].
    pub dist: f64,
    /// Unit tangent of the centreline there.
    pub tangent: [f64; 3],
    /// Tube radius there [m].
    pub radius: f64,
}

/// Projects `x` onto the tube's centreline polyline (global search).
#[must_use]
pub fn project(tube: &TubeGeometry, x: [f64; 3]) -> Foot {
    let mut best = Foot {
        s: 0.0,
        dist: f64::INFINITY,
        tangent: tube.axis,
        radius: tube.radius.first().copied().unwrap_or(0.0),
    };
    for k in 0..tube.points.len().saturating_sub(1) {
        let (a, b) = (tube.points[k], tube.points[k + 1]);
        let ab = sub(b, a);
        let l2 = dot(ab, ab);
        if l2 <= 0.0 {
            continue;
        }
        let w = (dot(sub(x, a), ab) / l2).clamp(0.0, 1.0);
        let p = [a[0] + w * ab[0], a[1] + w * ab[1], a[2] + w * ab[2]];
        let d = norm(sub(x, p));
        if d < best.dist {
            let l = l2.sqrt();
            best = Foot {
                s: tube.s[k] + w * (tube.s[k + 1] - tube.s[k]),
                dist: d,
                tangent: [ab[0] / l, ab[1] / l, ab[2] / l],
                radius: tube.radius[k] + w * (tube.radius[k + 1] - tube.radius[k]),
            };
        }
    }
    best
}

/// Angle between two unit vectors [rad].
#[must_use]
pub fn angle(a: [f64; 3], b: [f64; 3]) -> f64 {
    dot(a, b).clamp(-1.0, 1.0).acos()
}

/// Discrete curvature of the centreline at each vertex [1/m] (turning angle / mean length).
#[must_use]
pub fn curvature(tube: &TubeGeometry) -> Vec<f64> {
    let n = tube.points.len();
    let mut k = vec![0.0; n];
    for (i, ki) in k.iter_mut().enumerate().take(n.saturating_sub(1)).skip(1) {
        let e0 = sub(tube.points[i], tube.points[i - 1]);
        let e1 = sub(tube.points[i + 1], tube.points[i]);
        let (l0, l1) = (norm(e0), norm(e1));
        if l0 > 0.0 && l1 > 0.0 {
            let c = dot(e0, e1) / (l0 * l1);
            *ki = c.clamp(-1.0, 1.0).acos() / (0.5 * (l0 + l1));
        }
    }
    k
}
