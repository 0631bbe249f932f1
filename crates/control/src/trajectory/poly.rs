//! Polynomials in τ ∈ [0, 1] as coefficient slices Σ c_i τ^i: Horner evaluation, derivative, the
//! real-root finder on (0, 1) behind the exact envelope and limit check, and max |p| on [0, 1].

/// Horner evaluation of Σ c_i x^i.
pub(super) fn eval(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

/// Coefficients of the derivative of Σ c_i x^i.
pub(super) fn deriv(c: &[f64]) -> Vec<f64> {
    (1..c.len()).map(|i| i as f64 * c[i]).collect()
}

/// max |p(x)| over x ∈ [0, 1] (ends and interior critical points).
pub(super) fn max_abs(c: &[f64]) -> f64 {
    let mut xs = vec![0.0, 1.0];
    roots_in_unit(&deriv(c), &mut xs);
    xs.iter().map(|&x| eval(c, x).abs()).fold(0.0, f64::max)
}

/// Appends the real roots of Σ c_i x^i lying in the open interval (0, 1), in ascending order.
/// The critical points (roots of the derivative, found recursively) split [0, 1] into monotone
/// pieces; each sign change is then bisected to full precision.
pub(super) fn roots_in_unit(c: &[f64], out: &mut Vec<f64>) {
    let scale = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if scale == 0.0 {
        return;
    }
    let mut len = c.len();
    while len > 0 && c[len - 1].abs() <= 1e-13 * scale {
        len -= 1;
    }
    let c = &c[..len];
    match len {
        0 | 1 => {}
        2 => {
            let r = -c[0] / c[1];
            if r > 0.0 && r < 1.0 {
                out.push(r);
            }
        }
        _ => {
            let mut pts = vec![0.0];
            roots_in_unit(&deriv(c), &mut pts);
            pts.push(1.0);
            for w in pts.windows(2) {
                let (mut a, mut b) = (w[0], w[1]);
                let (fa, fb) = (eval(c, a), eval(c, b));
                if fa == 0.0 && a > 0.0 {
                    out.push(a);
                    continue;
                }
                if fa * fb < 0.0 {
                    let neg_a = fa < 0.0;
                    for _ in 0..200 {
                        let m = 0.5 * (a + b);
                        if m <= a || m >= b {
                            break;
                        }
                        let fm = eval(c, m);
                        if fm == 0.0 {
                            a = m;
                            b = m;
                            break;
                        }
                        if (fm < 0.0) == neg_a {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    out.push(0.5 * (a + b));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_root_finder() {
        // (x − 0.2)(x − 0.5)(x − 0.9)(x + 1) = x⁴ − 0.6x³ − 0.87x² + 0.64x − 0.09 → roots in (0,1): 0.2, 0.5, 0.9
        let c = [-0.09, 0.64, -0.87, -0.6, 1.0];
        let mut r = Vec::new();
        roots_in_unit(&c, &mut r);
        assert_eq!(r.len(), 3, "{r:?}");
        for (a, b) in r.iter().zip([0.2, 0.5, 0.9]) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
        // Double root at 0.5: (x − 0.5)² = x² − x + 0.25
        let mut r = Vec::new();
        roots_in_unit(&[0.25, -1.0, 1.0], &mut r);
        assert_eq!(r, vec![0.5]);
    }
}
