//! Small vector helpers: discrete curvature binormal and its gradient, parallel transport.

use nalgebra::{Matrix3, Vector3};

pub type V3 = Vector3<f64>;
pub type M3 = Matrix3<f64>;

/// Cross-product matrix: `skew(a) * b == a × b`.
#[must_use]
pub fn skew(a: &V3) -> M3 {
    M3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Discrete curvature binormal κb = 2 e_a × e_b / (|e_a||e_b| + e_a·e_b) (|κb| = 2 tan(φ/2),
/// φ the turning angle), and its Jacobians with respect to e_a and e_b.
#[must_use]
pub fn curvature_binormal(ea: &V3, eb: &V3) -> (V3, M3, M3) {
    let la = ea.norm();
    let lb = eb.norm();
    let chi = (la * lb + ea.dot(eb)).max(1e-12 * la * lb);
    let kb = ea.cross(eb) * (2.0 / chi);
    let dchi_a = ea * (lb / la) + eb;
    let dchi_b = eb * (la / lb) + ea;
    let ga = (skew(eb) * -2.0 - kb * dchi_a.transpose()) / chi;
    let gb = (skew(ea) * 2.0 - kb * dchi_b.transpose()) / chi;
    (kb, ga, gb)
}

/// Parallel transport of `u` from unit tangent `t0` to unit tangent `t1` (minimal rotation).
#[must_use]
pub fn parallel_transport(u: &V3, t0: &V3, t1: &V3) -> V3 {
    let b = t0.cross(t1);
    let s = b.norm();
    if s < 1e-14 {
        return *u;
    }
    let c = t0.dot(t1);
    let axis = b / s;
    // Rodrigues rotation by angle atan2(s, c) about axis.
    u * c + axis.cross(u) * s + axis * (axis.dot(u) * (1.0 - c))
}

/// Any unit vector perpendicular to unit `t`, preferring the projection of `hint`.
#[must_use]
pub fn perpendicular(t: &V3, hint: &V3) -> V3 {
    let p = hint - t * t.dot(hint);
    if p.norm() > 1e-9 {
        return p.normalize();
    }
    let alt = if t.x.abs() < 0.9 { V3::x() } else { V3::y() };
    (alt - t * t.dot(&alt)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curvature_gradient_matches_finite_differences() {
        let ea = V3::new(0.3, 0.1, -0.05);
        let eb = V3::new(0.25, 0.2, 0.07);
        let (_, ga, gb) = curvature_binormal(&ea, &eb);
        let h = 1e-7;
        for k in 0..3 {
            let mut d = V3::zeros();
            d[k] = h;
            let fa = (curvature_binormal(&(ea + d), &eb).0 - curvature_binormal(&(ea - d), &eb).0)
                / (2.0 * h);
            let fb = (curvature_binormal(&ea, &(eb + d)).0 - curvature_binormal(&ea, &(eb - d)).0)
                / (2.0 * h);
            for r in 0..3 {
                assert!((ga[(r, k)] - fa[r]).abs() < 1e-6, "ga {r}{k}");
                assert!((gb[(r, k)] - fb[r]).abs() < 1e-6, "gb {r}{k}");
            }
        }
    }

    #[test]
    fn curvature_magnitude_is_two_tan_half_angle() {
        let phi: f64 = 0.7;
        let ea = V3::new(1.0, 0.0, 0.0);
        let eb = V3::new(phi.cos(), phi.sin(), 0.0) * 2.0;
        let (kb, _, _) = curvature_binormal(&ea, &eb);
        assert!((kb.norm() - 2.0 * (phi / 2.0).tan()).abs() < 1e-12);
        assert!(kb.z > 0.0);
    }

    #[test]
    fn transport_maps_tangent_and_keeps_perpendicularity() {
        let t0 = V3::new(1.0, 0.0, 0.0);
        let t1 = V3::new(0.6, 0.8, 0.0);
        let u = V3::new(0.0, 0.0, 1.0);
        let w = parallel_transport(&V3::new(0.0, 1.0, 0.0), &t0, &t1);
        assert!(w.dot(&t1).abs() < 1e-12);
        assert!((parallel_transport(&u, &t0, &t1) - u).norm() < 1e-12);
        assert!((parallel_transport(&t0, &t0, &t1) - t1).norm() < 1e-12);
    }
}
