//! Building a trajectory: knot times and states from timed waypoints, from untimed waypoints by
//! time scaling to rate and acceleration limits, and from sampled tables.

use super::segment::{diff3, end_slope, spline_accels, spline_slopes, Knots};
use super::{Blend, Limits, Row, Trajectory, TrajectoryError, Waypoint};

impl Trajectory {
    /// Trajectory through timed waypoints (times strictly increasing; one waypoint gives a hold).
    pub fn through_waypoints(
        waypoints: &[Waypoint],
        blend: Blend,
    ) -> Result<Self, TrajectoryError> {
        if waypoints.is_empty() {
            return Err(TrajectoryError::TooFewPoints {
                found: 0,
                needed: 1,
            });
        }
        for (i, w) in waypoints.iter().enumerate() {
            if !(w.t.is_finite() && w.theta.iter().all(|x| x.is_finite())) {
                return Err(TrajectoryError::NonFiniteInput { index: i });
            }
            if i > 0 && w.t <= waypoints[i - 1].t {
                return Err(TrajectoryError::NotIncreasing {
                    index: i,
                    t: w.t,
                    prev: waypoints[i - 1].t,
                });
            }
        }
        let t: Vec<f64> = waypoints.iter().map(|w| w.t).collect();
        let p: Vec<[f64; 3]> = waypoints.iter().map(|w| w.theta).collect();
        Ok(Self::from_knots(&blend_knots(t, p, blend)))
    }

    /// Trajectory through untimed waypoints starting at `t0`, with segment durations chosen so
    /// that the rate and acceleration limits hold.
    ///
    /// Consecutive identical waypoints are merged. With [`Blend::Stop`] each segment gets the
    /// shortest rest-to-rest minimum-jerk duration, T = max_j max(15|Δθ_j|/(8 θ̇max_j),
    /// √(10|Δθ_j|/(√3 θ̈max_j))) (peak rate 15Δ/8T, peak acceleration 10Δ/(√3T²)), so every
    /// segment reaches a limit exactly. With [`Blend::Smooth`] the durations start from those
    /// values, are refined a few times by rescaling each segment by its own peak ratio
    /// max(rate/θ̇max, √(accel/θ̈max)), and the whole trajectory is finally stretched uniformly by
    /// the global peak ratio (uniform stretching by k divides rates by k and accelerations by k²
    /// exactly), so the limits hold and the tightest one is reached.
    pub fn time_scaled(
        points: &[[f64; 3]],
        limits: &Limits,
        blend: Blend,
        t0: f64,
    ) -> Result<Self, TrajectoryError> {
        limits.validate()?;
        if points.is_empty() {
            return Err(TrajectoryError::TooFewPoints {
                found: 0,
                needed: 1,
            });
        }
        if !t0.is_finite() {
            return Err(TrajectoryError::NonFiniteInput { index: 0 });
        }
        let mut p: Vec<[f64; 3]> = Vec::with_capacity(points.len());
        let mut durations: Vec<f64> = Vec::new();
        for (i, q) in points.iter().enumerate() {
            if !q.iter().all(|x| x.is_finite()) {
                return Err(TrajectoryError::NonFiniteInput { index: i });
            }
            if let Some(prev) = p.last() {
                let mut tseg: f64 = 0.0;
                for j in 0..3 {
                    let d = (q[j] - prev[j]).abs();
                    tseg = tseg
                        .max(15.0 * d / (8.0 * limits.rate_max[j]))
                        .max((10.0 * d / (3f64.sqrt() * limits.accel_max[j])).sqrt());
                }
                if !(tseg > 0.0 && tseg.is_finite()) {
                    continue; // duplicate waypoint
                }
                durations.push(tseg);
            }
            p.push(*q);
        }
        let times_of = |d: &[f64]| {
            let mut t = Vec::with_capacity(d.len() + 1);
            t.push(t0);
            let mut acc = t0;
            for &x in d {
                acc += x;
                t.push(acc);
            }
            t
        };
        if blend == Blend::Stop || durations.len() <= 1 {
            return Ok(Self::from_knots(&blend_knots(
                times_of(&durations),
                p,
                Blend::Stop,
            )));
        }
        let ratio = |rate: f64, accel: f64, j: usize| -> f64 {
            (rate / limits.rate_max[j]).max((accel / limits.accel_max[j]).sqrt())
        };
        for _ in 0..12 {
            let traj =
                Self::from_knots(&blend_knots(times_of(&durations), p.clone(), Blend::Smooth));
            let mut converged = true;
            for (s, d) in traj.segs.iter().zip(durations.iter_mut()) {
                let pk = s.peaks();
                let f = (0..3)
                    .map(|j| ratio(pk.rate[j], pk.accel[j], j))
                    .fold(0.0, f64::max);
                if f > 0.0 && f.is_finite() {
                    if (f - 1.0).abs() > 1e-3 {
                        converged = false;
                    }
                    *d *= f;
                }
            }
            if converged {
                break;
            }
        }
        let traj = Self::from_knots(&blend_knots(times_of(&durations), p.clone(), Blend::Smooth));
        let pk = traj.peaks();
        let k = (0..3)
            .map(|j| ratio(pk.rate[j], pk.accel[j], j))
            .fold(0.0, f64::max);
        if k > 0.0 && k.is_finite() {
            for d in durations.iter_mut() {
                *d *= k;
            }
        }
        Ok(Self::from_knots(&blend_knots(
            times_of(&durations),
            p,
            Blend::Smooth,
        )))
    }

    /// Trajectory through a sampled table (see the module documentation for how missing rates
    /// and the knot accelerations are derived); times must be strictly increasing.
    pub fn from_rows(rows: &[Row]) -> Result<Self, TrajectoryError> {
        if rows.is_empty() {
            return Err(TrajectoryError::TooFewPoints {
                found: 0,
                needed: 1,
            });
        }
        let has_rates = rows[0].theta_dot.is_some();
        for (i, r) in rows.iter().enumerate() {
            if r.theta_dot.is_some() != has_rates {
                return Err(TrajectoryError::MixedRates { index: i });
            }
            let finite = r.t.is_finite()
                && r.theta.iter().all(|x| x.is_finite())
                && r.theta_dot.is_none_or(|v| v.iter().all(|x| x.is_finite()));
            if !finite {
                return Err(TrajectoryError::NonFiniteInput { index: i });
            }
            if i > 0 && r.t <= rows[i - 1].t {
                return Err(TrajectoryError::NotIncreasing {
                    index: i,
                    t: r.t,
                    prev: rows[i - 1].t,
                });
            }
        }
        let n = rows.len();
        let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
        let p: Vec<[f64; 3]> = rows.iter().map(|r| r.theta).collect();
        let mut v = vec![[0.0; 3]; n];
        let mut a = vec![[0.0; 3]; n];
        if n >= 2 {
            for j in 0..3 {
                let (vj, aj) = if has_rates {
                    let vj: Vec<f64> = rows.iter().map(|r| r.theta_dot.unwrap()[j]).collect();
                    let aj = diff3(&t, &vj);
                    (vj, aj)
                } else {
                    let y: Vec<f64> = p.iter().map(|q| q[j]).collect();
                    let m = n.min(4);
                    let m0 = end_slope(&t[..m], &y[..m]);
                    let tr: Vec<f64> = t[n - m..].iter().rev().copied().collect();
                    let yr: Vec<f64> = y[n - m..].iter().rev().copied().collect();
                    let mn = end_slope(&tr, &yr);
                    let vj = spline_slopes(&t, &y, m0, mn);
                    let aj = spline_accels(&t, &y, &vj);
                    (vj, aj)
                };
                for i in 0..n {
                    v[i][j] = vj[i];
                    a[i][j] = aj[i];
                }
            }
        } else if let Some(r) = rows[0].theta_dot {
            v[0] = r;
        }
        Ok(Self::from_knots(&Knots { t, p, v, a }))
    }
}

/// Knot states for waypoints (t, p) under the given blend.
fn blend_knots(t: Vec<f64>, p: Vec<[f64; 3]>, blend: Blend) -> Knots {
    let n = t.len();
    let mut v = vec![[0.0; 3]; n];
    let mut a = vec![[0.0; 3]; n];
    if blend == Blend::Smooth && n >= 3 {
        for j in 0..3 {
            let y: Vec<f64> = p.iter().map(|q| q[j]).collect();
            let m = spline_slopes(&t, &y, 0.0, 0.0);
            let acc = spline_accels(&t, &y, &m);
            for i in 1..n - 1 {
                v[i][j] = m[i];
                a[i][j] = acc[i];
            }
        }
    }
    Knots { t, p, v, a }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use super::*;
    use crate::ids::Joint;

    #[test]
    fn waypoints_are_interpolated_and_ends_at_rest() {
        let wps = waypoints();
        for blend in [Blend::Stop, Blend::Smooth] {
            let tr = Trajectory::through_waypoints(&wps, blend).unwrap();
            for w in &wps {
                let s = tr.sample(w.t);
                for j in 0..3 {
                    assert!((s.theta[j] - w.theta[j]).abs() < 1e-12);
                    if blend == Blend::Stop {
                        assert!(s.theta_dot[j].abs() < 1e-12 && s.theta_ddot[j].abs() < 1e-12);
                    }
                }
            }
            for t in [0.0, 7.0] {
                let s = tr.sample(t);
                assert!(s
                    .theta_dot
                    .iter()
                    .chain(&s.theta_ddot)
                    .all(|x| x.abs() < 1e-12));
            }
        }
        // Smooth really passes through interior waypoints without stopping.
        let tr = Trajectory::through_waypoints(&wps, Blend::Smooth).unwrap();
        assert!(tr.sample(2.0).theta_dot[0].abs() > 1e-3);
    }

    #[test]
    fn time_scaled_respects_limits_and_passes_through_waypoints() {
        let lim = limits();
        let pts = untimed();
        for blend in [Blend::Stop, Blend::Smooth] {
            let tr = Trajectory::time_scaled(&pts, &lim, blend, 1.0).unwrap();
            assert_eq!(tr.start_time(), 1.0);
            // Passes through every waypoint, at its knot, in order.
            assert_eq!(tr.knot_times().len(), pts.len());
            for (tk, p) in tr.knot_times().iter().zip(&pts) {
                let s = tr.sample(*tk);
                for (got, want) in s.theta.iter().zip(p) {
                    assert!((got - want).abs() < 1e-12, "{blend:?}");
                }
            }
            // Dense sampling: limits hold, and the tightest one is (nearly) reached.
            let (mut vmax, mut amax) = ([0.0f64; 3], [0.0f64; 3]);
            let n = 200_000;
            for i in 0..=n {
                let s = tr.sample(tr.start_time() + tr.duration() * i as f64 / n as f64);
                for j in 0..3 {
                    vmax[j] = vmax[j].max(s.theta_dot[j].abs());
                    amax[j] = amax[j].max(s.theta_ddot[j].abs());
                }
            }
            let mut tight: f64 = 0.0;
            for j in 0..3 {
                assert!(
                    vmax[j] <= lim.rate_max[j] * (1.0 + 1e-9),
                    "{blend:?} rate j={j}: {}",
                    vmax[j]
                );
                assert!(
                    amax[j] <= lim.accel_max[j] * (1.0 + 1e-9),
                    "{blend:?} accel j={j}: {}",
                    amax[j]
                );
                tight = tight
                    .max(vmax[j] / lim.rate_max[j])
                    .max(amax[j] / lim.accel_max[j]);
            }
            assert!(
                tight > 0.999,
                "{blend:?}: not time-optimal at all, tightest ratio {tight}"
            );
            tr.check(&wide_envelope(), &lim).unwrap();
            let pk = tr.peaks();
            for j in 0..3 {
                assert!(
                    pk.rate[j] >= vmax[j] - 1e-12 && pk.rate[j] <= vmax[j] * (1.0 + 1e-6) + 1e-15
                );
                assert!(pk.accel[j] >= amax[j] - 1e-12);
            }
        }
        // Every Stop segment is individually tight; Smooth beats Stop on this path.
        let stop = Trajectory::time_scaled(&pts, &lim, Blend::Stop, 0.0).unwrap();
        let smooth = Trajectory::time_scaled(&pts, &lim, Blend::Smooth, 0.0).unwrap();
        for s in &stop.segs {
            let pk = s.peaks();
            let r = (0..3)
                .map(|j| (pk.rate[j] / lim.rate_max[j]).max(pk.accel[j] / lim.accel_max[j]))
                .fold(0.0, f64::max);
            assert!((r - 1.0).abs() < 1e-9, "{r}");
        }
        assert!(
            smooth.duration() < stop.duration(),
            "{} vs {}",
            smooth.duration(),
            stop.duration()
        );
    }

    #[test]
    fn time_scaled_merges_duplicates_and_validates() {
        let lim = limits();
        let tr = Trajectory::time_scaled(&[[0.1; 3], [0.1; 3], [0.3; 3]], &lim, Blend::Smooth, 0.0)
            .unwrap();
        assert_eq!(tr.knot_times().len(), 2);
        let hold = Trajectory::time_scaled(&[[0.1; 3]], &lim, Blend::Stop, 4.0).unwrap();
        assert_eq!(hold.sample(9.0).theta, [0.1; 3]);
        let bad = Limits {
            rate_max: [0.1, -1.0, 0.1],
            accel_max: [0.1; 3],
        };
        let e = Trajectory::time_scaled(&untimed(), &bad, Blend::Stop, 0.0).unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::InvalidLimits {
                joint: Joint::Shoulder,
                quantity: "rate_max",
                value: -1.0
            }
        );
        assert!(e.to_string().contains("shoulder rate_max"));
        assert!(matches!(
            Trajectory::time_scaled(&[], &lim, Blend::Stop, 0.0),
            Err(TrajectoryError::TooFewPoints { .. })
        ));
    }

    #[test]
    fn table_with_derived_rates_reproduces_derivative() {
        let tr = sampled_table(false);
        let (mut e0, mut e1, mut e2) = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..=3000 {
            let t = tr.start_time() + tr.duration() * i as f64 / 3000.0;
            let s = tr.sample(t);
            e0 = e0.max((s.theta_dot[0] - t.cos()).abs());
            e1 = e1.max((s.theta_dot[1] + (2.0 * t).sin()).abs());
            e2 = e2.max((s.theta_dot[2] - (0.2 * t - 0.06 * t * t)).abs());
            assert!((s.theta[0] - t.sin()).abs() < 2e-5);
        }
        // Spline derivative error ~ h³‖f⁗‖/24 with h ≤ 0.074 s: measured 5e-6 and 4e-4.
        assert!(e0 < 2e-5, "{e0}");
        assert!(e1 < 1e-3, "{e1}");
        assert!(e2 < 1e-9, "a cubic must be reproduced exactly: {e2}");
        // With given rates, the rates are honoured at the knots.
        let tr = sampled_table(true);
        for &t in tr.knot_times() {
            assert!((tr.sample(t).theta_dot[0] - t.cos()).abs() < 1e-12);
        }
    }

    #[test]
    fn table_validation() {
        let r = |t: f64, d: Option<[f64; 3]>| Row {
            t,
            theta: [0.0; 3],
            theta_dot: d,
        };
        assert_eq!(
            Trajectory::from_rows(&[r(0.0, None), r(0.0, None)]).unwrap_err(),
            TrajectoryError::NotIncreasing {
                index: 1,
                t: 0.0,
                prev: 0.0
            }
        );
        assert_eq!(
            Trajectory::from_rows(&[r(0.0, None), r(1.0, Some([0.0; 3]))]).unwrap_err(),
            TrajectoryError::MixedRates { index: 1 }
        );
        assert_eq!(
            Trajectory::from_rows(&[r(0.0, None), r(f64::NAN, None)]).unwrap_err(),
            TrajectoryError::NonFiniteInput { index: 1 }
        );
        // Two rows: a straight line.
        let tr = Trajectory::from_rows(&[
            Row {
                t: 0.0,
                theta: [0.0; 3],
                theta_dot: None,
            },
            Row {
                t: 2.0,
                theta: [1.0, 0.0, -1.0],
                theta_dot: None,
            },
        ])
        .unwrap();
        assert!((tr.sample(0.5).theta_dot[0] - 0.5).abs() < 1e-12);
        assert!((tr.sample(1.5).theta[2] + 0.75).abs() < 1e-12);
    }
}
