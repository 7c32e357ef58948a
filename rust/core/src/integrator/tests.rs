//! Tests of the steppers: observed orders, dense output, work counts, clipping, resets,
//! event location on the dense output, errors.

use super::*;
use nalgebra::{SVector, Vector1, Vector2};

fn dopri(rtol: f64) -> Method {
    Method::dopri5(rtol, false)
}

fn fixed_dopri(h: f64) -> Method {
    Method::Dopri5 {
        rtol: 1e10,
        atol: 1e10,
        h_max: h,
        h_init: h,
        scale_atol: false,
    }
}

fn decay(_t: f64, y: &Vector1<f64>) -> Vector1<f64> {
    -y
}

fn oscillator(_t: f64, y: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(y[1], -y[0])
}

fn integrate<const N: usize>(
    method: Method,
    y0: SVector<f64, N>,
    t_end: f64,
    mut rhs: impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
) -> Stepper<N> {
    let mut s = Stepper::new(method, 0.0, y0).unwrap();
    let mut n = 0;
    while s.t() < t_end {
        s.step(&mut rhs, t_end).unwrap();
        n += 1;
        assert!(n < 200_000, "too many steps");
    }
    assert_eq!(s.t(), t_end);
    s
}

fn osc_error(method: Method, t_end: f64) -> f64 {
    let s = integrate(method, Vector2::new(1.0, 0.0), t_end, oscillator);
    (s.y() - Vector2::new(t_end.cos(), -t_end.sin())).norm()
}

#[test]
fn dopri5_decay_error_decreases_with_rtol() {
    let mut prev = f64::INFINITY;
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let s = integrate(dopri(rtol), Vector1::new(1.0), 10.0, decay);
        let err = (s.y()[0] - (-10.0f64).exp()).abs();
        eprintln!("decay rtol {rtol:e}: err {err:e}, {:?}", s.counters());
        assert!(err < prev, "error did not decrease: {err} >= {prev}");
        prev = err;
    }
    assert!(prev < 1e-8, "rtol 1e-10 error {prev}");
}

#[test]
fn dopri5_oscillator_error_decreases_with_rtol() {
    let mut prev = f64::INFINITY;
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let err = osc_error(dopri(rtol), 10.0);
        eprintln!("oscillator rtol {rtol:e}: err {err:e}");
        assert!(err < prev, "error did not decrease: {err} >= {prev}");
        prev = err;
    }
    assert!(prev < 1e-8, "rtol 1e-10 error {prev}");
}

fn observed_order(errs: &[f64]) -> Vec<f64> {
    errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Asserts the observed orders of the `errs` at halving steps are all within `range`.
fn assert_orders(what: &str, errs: &[f64], range: std::ops::RangeInclusive<f64>) {
    let orders = observed_order(errs);
    eprintln!("{what} errors {errs:?} orders {orders:?}");
    for p in orders {
        assert!(range.contains(&p), "{what} observed order {p}");
    }
}

/// The oscillator's error over 10 s with `method(h)` at each fixed step of `hs`.
fn fixed_step_errors(method: impl Fn(f64) -> Method, hs: [f64; 3]) -> Vec<f64> {
    hs.iter().map(|&h| osc_error(method(h), 10.0)).collect()
}

#[test]
fn rk4_observed_order_is_four() {
    let errs = fixed_step_errors(|h| Method::Rk4 { h }, [0.1, 0.05, 0.025]);
    assert_orders("RK4", &errs, 3.8..=4.2);
}

#[test]
fn dopri5_fixed_step_observed_order_is_five() {
    let errs = fixed_step_errors(fixed_dopri, [0.2, 0.1, 0.05]);
    assert_orders("DOPRI5 fixed-step", &errs, 4.7..=5.3);
    // The fixed step really was fixed: 10 / 0.1 = 100 steps, no rejections.
    let s = integrate(fixed_dopri(0.1), Vector2::new(1.0, 0.0), 10.0, oscillator);
    assert_eq!(s.counters().n_accepted, 100);
    assert_eq!(s.counters().n_rejected, 0);
}

/// Local error of the continuous extension is O(h^5) (4th-order interpolant): halving h
/// divides the maximum interpolation error over one step by ~32.
#[test]
fn dopri5_dense_output_order() {
    let max_dense_err = |h: f64| {
        let mut s = Stepper::new(fixed_dopri(h), 0.0, Vector2::new(1.0, 0.0)).unwrap();
        s.step(&mut oscillator, 1.0).unwrap();
        let mut m: f64 = 0.0;
        for i in 1..20 {
            let t = h * i as f64 / 20.0;
            let e = (s.dense(t) - Vector2::new(t.cos(), -t.sin())).norm();
            m = m.max(e);
        }
        m
    };
    let errs = [max_dense_err(0.4), max_dense_err(0.2), max_dense_err(0.1)];
    assert_orders("dense local", &errs, 4.6..=5.4);
}

#[test]
fn dense_output_matches_sine() {
    let mut rhs = |t: f64, _y: &Vector1<f64>| Vector1::new(t.cos());
    let mut s = Stepper::new(dopri(1e-9), 0.0, Vector1::new(0.0)).unwrap();
    let mut worst: f64 = 0.0;
    let mut points = 0;
    while s.t() < 20.0 {
        s.step(&mut rhs, 20.0).unwrap();
        let (a, b) = (s.t_prev(), s.t());
        assert_eq!(s.dense(a), *s.y_prev());
        assert_eq!(s.dense(b), *s.y());
        for i in 1..10 {
            let t = a + (b - a) * i as f64 / 10.0;
            worst = worst.max((s.dense(t)[0] - t.sin()).abs());
            points += 1;
        }
    }
    eprintln!("dense vs sin: worst {worst:e} over {points} points");
    assert!(points > 100);
    assert!(worst < 1e-6, "dense error {worst}");
}

#[test]
fn rk4_hermite_dense_output() {
    // Hermite on exact-ish end data: error O(h^4) locally; endpoints exact.
    let mut s = Stepper::new(Method::Rk4 { h: 0.1 }, 0.0, Vector2::new(1.0, 0.0)).unwrap();
    s.step(&mut oscillator, 1.0).unwrap();
    assert_eq!(s.t(), 0.1);
    assert_eq!(s.dense(0.0), Vector2::new(1.0, 0.0));
    assert_eq!(s.dense(0.1), *s.y());
    for i in 1..10 {
        let t = 0.01 * i as f64;
        let e = (s.dense(t) - Vector2::new(t.cos(), -t.sin())).norm();
        assert!(e < 1e-6, "RK4 dense error {e} at {t}");
    }
}

#[test]
fn rhs_count_is_six_per_step_after_first() {
    let mut calls = 0u64;
    let mut rhs = |_t: f64, y: &Vector2<f64>| {
        calls += 1;
        Vector2::new(y[1], -y[0])
    };
    let mut s = Stepper::new(dopri(1e-8), 0.0, Vector2::new(1.0, 0.0)).unwrap();
    s.step(&mut rhs, 100.0).unwrap();
    let c0 = s.counters();
    // f(t0) + hinit probe + 6 per trial.
    assert_eq!(c0.n_rhs, 2 + 6 * (c0.n_accepted + c0.n_rejected));
    let mut steps = 0;
    while s.t() < 100.0 {
        let before = s.counters();
        s.step(&mut rhs, 100.0).unwrap();
        let after = s.counters();
        let trials =
            (after.n_accepted - before.n_accepted) + (after.n_rejected - before.n_rejected);
        assert_eq!(after.n_rhs - before.n_rhs, 6 * trials);
        steps += 1;
    }
    let c = s.counters();
    assert_eq!(c.n_rhs, calls);
    eprintln!("oscillator to t=100 at rtol 1e-8: {c:?} ({steps} steps after the first)");
    assert!(
        c.n_rejected * 10 < c.n_accepted,
        "too many rejections: {c:?}"
    );

    // Explicit h_init: no hinit probe.
    let m = Method::Dopri5 {
        rtol: 1e-8,
        atol: 1e-8,
        h_max: 1.0,
        h_init: 1e-3,
        scale_atol: false,
    };
    let mut s = Stepper::new(m, 0.0, Vector2::new(1.0, 0.0)).unwrap();
    s.step(&mut oscillator, 1.0).unwrap();
    let c = s.counters();
    assert_eq!(c.n_rhs, 1 + 6 * (c.n_accepted + c.n_rejected));

    // RK4: 5 for the first step, 4 afterwards.
    let mut s = Stepper::new(Method::Rk4 { h: 0.1 }, 0.0, Vector2::new(1.0, 0.0)).unwrap();
    s.step(&mut oscillator, 1.0).unwrap();
    assert_eq!(s.counters().n_rhs, 5);
    s.step(&mut oscillator, 1.0).unwrap();
    assert_eq!(s.counters().n_rhs, 9);
}

#[test]
fn scaled_atol_is_per_component() {
    // Two decoupled oscillators, the second in units 1000x larger. With the scale, the
    // error test weighs both alike: the step count equals that of one oscillator in unit
    // size, and the large one's error relative to its size matches the small one's.
    let rhs = |_t: f64, y: &SVector<f64, 4>| SVector::<f64, 4>::new(y[1], -y[0], y[3], -y[2]);
    let m = |scale_atol| Method::Dopri5 {
        rtol: 1e-6,
        atol: 1e-6,
        h_max: 1.0,
        h_init: 0.0,
        scale_atol,
    };
    let y0 = SVector::<f64, 4>::new(0.0, 1.0, 0.0, 1000.0);
    let scale = SVector::<f64, 4>::new(1.0, 1.0, 1000.0, 1000.0);
    let run = |method, scale: &SVector<f64, 4>| {
        let mut s = Stepper::new(method, 0.0, y0)
            .unwrap()
            .with_atol_scale(scale)
            .unwrap();
        let mut f = rhs;
        while s.t() < 20.0 {
            s.step(&mut f, 20.0).unwrap();
        }
        s
    };
    let scaled = run(m(true), &scale);
    assert_eq!(scaled.atol()[2], 1e-3);
    assert_eq!(scaled.atol()[0], 1e-6);
    // The scale is ignored without scale_atol.
    let plain = run(m(false), &scale);
    assert_eq!(plain.atol()[2], 1e-6);
    assert!(scaled.counters().n_rhs < plain.counters().n_rhs);
    let e_small = (scaled.y()[0] - 20f64.sin()).abs();
    let e_large = (scaled.y()[2] - 1000.0 * 20f64.sin()).abs() / 1000.0;
    assert!(
        e_large < 3.0 * e_small + 1e-12,
        "{e_large:e} vs {e_small:e}"
    );
    assert!(e_small < 1e-4);
    // Bad scales are rejected, naming the field.
    let bad = SVector::<f64, 4>::new(1.0, 0.0, 1.0, 1.0);
    let e = Stepper::new(m(true), 0.0, y0)
        .unwrap()
        .with_atol_scale(&bad)
        .unwrap_err();
    assert!(e.to_string().contains("atol_scale"), "{e}");
}

#[test]
fn last_evaluation_of_a_step_is_at_the_accepted_point() {
    // A far too large initial step makes DOPRI5 reject trials before accepting.
    let big_first_step = Method::Dopri5 {
        rtol: 1e-8,
        atol: 1e-8,
        h_max: 10.0,
        h_init: 5.0,
        scale_atol: false,
    };
    for method in [big_first_step, Method::Rk4 { h: 0.3 }] {
        let mut s = Stepper::new(method, 0.0, Vector2::new(1.0, 0.0)).unwrap();
        let last = std::cell::Cell::new((f64::NAN, Vector2::zeros()));
        let mut rhs = |t: f64, y: &Vector2<f64>| {
            last.set((t, *y));
            oscillator(t, y)
        };
        for _ in 0..20 {
            s.step(&mut rhs, 10.0).unwrap();
            assert_eq!(last.get(), (s.t(), *s.y()));
        }
        assert!(s.counters().n_rejected > 0 || matches!(method, Method::Rk4 { .. }));
    }
}

#[test]
fn clipping_lands_exactly_and_keeps_the_hint() {
    let mut s = Stepper::new(dopri(1e-6), 0.0, Vector1::new(1.0)).unwrap();
    for &lim in &[0.1, 0.3337, 1.0 / 3.0 + 0.5, 2.0, 2.0 + 1e-9, 7.123456789] {
        while s.t() < lim {
            s.step(&mut decay, lim).unwrap();
            assert!(s.t() <= lim);
        }
        assert_eq!(s.t(), lim);
        assert!((s.y()[0] - (-lim).exp()).abs() < 1e-5);
    }
    // Free-running steps are large; a tiny clipped step must not shrink the next one.
    let hint = s.next_h();
    assert!(hint > 0.1, "hint {hint}");
    let t = s.t();
    s.step(&mut decay, t + 1e-7).unwrap();
    assert_eq!(s.t(), t + 1e-7);
    assert!(s.next_h() >= hint, "hint shrank {} -> {}", hint, s.next_h());
    s.step(&mut decay, f64::INFINITY).unwrap();
    assert!(
        s.last_h() >= 0.5 * hint,
        "next step {} vs hint {hint}",
        s.last_h()
    );

    // RK4: fixed steps, the last one shortened.
    let mut s = Stepper::new(Method::Rk4 { h: 0.3 }, 0.0, Vector1::new(1.0)).unwrap();
    let mut hs = vec![];
    while s.t() < 1.0 {
        s.step(&mut decay, 1.0).unwrap();
        hs.push(s.last_h());
    }
    assert_eq!(s.t(), 1.0);
    assert_eq!(hs.len(), 4);
    assert!((hs[3] - 0.1).abs() < 1e-12);
}

#[test]
fn t_limit_not_ahead_is_an_error() {
    let mut s = Stepper::new(dopri(1e-6), 1.0, Vector1::new(1.0)).unwrap();
    assert!(matches!(
        s.step(&mut decay, 1.0),
        Err(CoreError::Integration { .. })
    ));
    assert!(s.step(&mut decay, 0.5).is_err());
    assert!(s.step(&mut decay, f64::NAN).is_err());
    assert_eq!(s.t(), 1.0);
}

/// y' = -y until t1 = 1, then the state jumps by +0.5 and the RHS becomes y' = -3y.
#[test]
fn reset_after_discontinuity() {
    for method in [dopri(1e-10), Method::Rk4 { h: 1e-3 }] {
        let mut phase = 1;
        let mut rhs = |_t: f64, y: &Vector1<f64>| if phase == 1 { -y } else { -3.0 * y };
        let t1 = 1.0;
        let mut s = Stepper::new(method, 0.0, Vector1::new(1.0)).unwrap();
        while s.t() < t1 {
            s.step(&mut rhs, t1).unwrap();
        }
        assert_eq!(s.t(), t1);
        let hint = s.next_h();
        let y1 = s.y()[0] + 0.5;
        phase = 2;
        let mut rhs = |_t: f64, y: &Vector1<f64>| if phase == 1 { -y } else { -3.0 * y };
        s.reset(t1, Vector1::new(y1));
        assert_eq!(s.next_h(), hint);
        assert_eq!(s.t_prev(), t1);
        assert_eq!(s.dense(1.5), Vector1::new(y1));
        let before = s.counters();
        s.step(&mut rhs, 3.0).unwrap();
        let after = s.counters();
        if let Method::Dopri5 { .. } = method {
            // Fresh f(t1) + 6 per trial.
            let trials =
                (after.n_accepted - before.n_accepted) + (after.n_rejected - before.n_rejected);
            assert_eq!(after.n_rhs - before.n_rhs, 1 + 6 * trials);
        }
        while s.t() < 3.0 {
            s.step(&mut rhs, 3.0).unwrap();
        }
        let exact = ((-1.0f64).exp() + 0.5) * (-3.0 * (3.0 - t1)).exp();
        let err = (s.y()[0] - exact).abs();
        eprintln!("{method:?}: piecewise error {err:e}");
        assert!(err < 1e-9, "piecewise error {err}");
    }
}

/// Without `reset`, the stale FSAL derivative makes the first step after the switch wrong:
/// this checks that the test above really exercises the reset.
#[test]
fn stale_fsal_without_reset_is_detectably_wrong() {
    let run = |do_reset: bool| {
        let mut s = Stepper::new(fixed_dopri(0.25), 0.0, Vector1::new(1.0)).unwrap();
        while s.t() < 1.0 {
            s.step(&mut |_t: f64, y: &Vector1<f64>| -y, 1.0).unwrap();
        }
        let y1 = *s.y();
        if do_reset {
            s.reset(1.0, y1);
        }
        s.step(&mut |_t: f64, y: &Vector1<f64>| -3.0 * y, 1.25)
            .unwrap();
        let exact = y1[0] * (-3.0f64 * 0.25).exp();
        (s.y()[0] - exact).abs()
    };
    let good = run(true);
    let bad = run(false);
    assert!(good < 1e-4, "with reset {good}");
    assert!(bad > 100.0 * good, "without reset {bad} vs {good}");
}

/// Event location: integrate a falling body and locate y = 0 on the dense output.
fn ground_time(mut rhs: impl FnMut(f64, &Vector2<f64>) -> Vector2<f64>, y0: Vector2<f64>) -> f64 {
    let mut s = Stepper::new(dopri(1e-11), 0.0, y0).unwrap();
    loop {
        s.step(&mut rhs, 1e3).unwrap();
        if s.y()[0] <= 0.0 {
            let root = find_root(
                |t| s.dense(t)[0],
                s.t_prev(),
                s.y_prev()[0],
                s.t(),
                s.y()[0],
                1e-13,
            );
            return root.unwrap();
        }
    }
}

#[test]
fn event_location_falling_body() {
    let g = 9.80665;
    let (h0, v0) = (100.0, 5.0);
    let t = ground_time(|_t, y| Vector2::new(y[1], -g), Vector2::new(h0, v0));
    let exact = (v0 + (v0 * v0 + 2.0 * g * h0).sqrt()) / g;
    eprintln!("vacuum fall: |dt| = {:e}", (t - exact).abs());
    assert!((t - exact).abs() < 1e-9, "{t} vs {exact}");

    // Quadratic drag from rest: h = h0 - ln(cosh(sqrt(g k) t)) / k.
    let k = 0.01;
    let t = ground_time(
        |_t, y| Vector2::new(y[1], -g + k * y[1] * y[1]),
        Vector2::new(h0, 0.0),
    );
    let exact = (k * h0).exp().acosh() / (g * k).sqrt();
    eprintln!("drag fall: |dt| = {:e}", (t - exact).abs());
    assert!((t - exact).abs() < 1e-9, "{t} vs {exact}");
}

#[test]
fn non_finite_rhs_is_an_error() {
    for method in [dopri(1e-6), Method::Rk4 { h: 0.1 }] {
        let mut s = Stepper::new(method, 0.0, Vector1::new(1.0)).unwrap();
        let r = s.step(
            &mut |_t: f64, _y: &Vector1<f64>| Vector1::new(f64::NAN),
            1.0,
        );
        assert!(
            matches!(
                r,
                Err(CoreError::Integration {
                    non_finite: true,
                    ..
                })
            ),
            "{r:?}"
        );
        assert_eq!(s.t(), 0.0);
    }
    // NaN only beyond y = 1.5 (y = t): DOPRI5 retries smaller steps, then fails cleanly.
    let mut rhs =
        |_t: f64, y: &Vector1<f64>| Vector1::new(if y[0] > 1.5 { f64::INFINITY } else { 1.0 });
    let mut s = Stepper::new(dopri(1e-6), 0.0, Vector1::new(0.0)).unwrap();
    let mut result = Ok(());
    for _ in 0..10_000 {
        result = s.step(&mut rhs, 10.0);
        if result.is_err() {
            break;
        }
    }
    let err = result.unwrap_err();
    eprintln!("{err} after {:?}", s.counters());
    assert!(matches!(
        err,
        CoreError::Integration {
            non_finite: true,
            ..
        }
    ));
    assert!(s.t() <= 1.5 && s.t() > 1.4, "t = {}", s.t());
    // RK4 crossing into the NaN region errors immediately.
    let mut s = Stepper::new(Method::Rk4 { h: 0.1 }, 0.0, Vector1::new(0.0)).unwrap();
    let mut n = 0;
    let err = loop {
        match s.step(&mut rhs, 10.0) {
            Ok(()) => n += 1,
            Err(e) => break e,
        }
    };
    assert!(matches!(
        err,
        CoreError::Integration {
            non_finite: true,
            ..
        }
    ));
    assert!(n <= 15);
    // A non-finite state handed to reset is reported, not integrated.
    let mut s = Stepper::new(dopri(1e-6), 0.0, Vector1::new(1.0)).unwrap();
    s.reset(0.0, Vector1::new(f64::NAN));
    assert!(matches!(
        s.step(&mut decay, 1.0),
        Err(CoreError::Integration {
            non_finite: true,
            ..
        })
    ));
    // A step-size underflow on finite values is a failure of the step control instead: a
    // derivative of 1e20 with a sign that flips with the last bits of t is never
    // integrated to 1e-6, at any step.
    let mut noisy =
        |t: f64, _y: &Vector1<f64>| Vector1::new(if t.to_bits() & 8 == 0 { 1e20 } else { -1e20 });
    let mut s = Stepper::new(dopri(1e-6), 0.0, Vector1::new(1.0)).unwrap();
    let err = loop {
        if let Err(e) = s.step(&mut noisy, 1.0) {
            break e;
        }
        assert!(s.counters().n_accepted < 1000, "never underflowed");
    };
    assert!(err.to_string().contains("underflow"), "{err}");
    assert!(matches!(
        err,
        CoreError::Integration {
            non_finite: false,
            ..
        }
    ));
}

#[test]
fn invalid_parameters_are_rejected() {
    let field = |m: Method| match Stepper::new(m, 0.0, Vector1::new(1.0)) {
        Err(CoreError::InvalidValue { field, .. }) => field,
        other => panic!("expected InvalidValue, got {:?}", other.map(|_| ())),
    };
    let ok = Method::Dopri5 {
        rtol: 1e-6,
        atol: 1e-9,
        h_max: 1.0,
        h_init: 0.0,
        scale_atol: false,
    };
    assert!(Stepper::new(ok, 0.0, Vector1::new(1.0)).is_ok());
    let with = |rtol, atol, h_max, h_init| Method::Dopri5 {
        rtol,
        atol,
        h_max,
        h_init,
        scale_atol: false,
    };
    assert_eq!(field(with(0.0, 1e-9, 1.0, 0.0)), "rtol");
    assert_eq!(field(with(f64::NAN, 1e-9, 1.0, 0.0)), "rtol");
    assert_eq!(field(with(1e-6, -1.0, 1.0, 0.0)), "atol");
    assert_eq!(field(with(1e-6, 1e-9, f64::INFINITY, 0.0)), "h_max");
    assert_eq!(field(with(1e-6, 1e-9, 1.0, f64::NAN)), "h_init");
    assert_eq!(field(Method::Rk4 { h: 0.0 }), "h");
    assert_eq!(field(Method::Rk4 { h: f64::NAN }), "h");
    assert!(matches!(
        Stepper::new(ok, f64::NAN, Vector1::new(1.0)),
        Err(CoreError::InvalidValue { .. })
    ));
    assert!(matches!(
        Stepper::new(ok, 0.0, Vector1::new(f64::INFINITY)),
        Err(CoreError::InvalidValue { .. })
    ));
    // h_init above h_max is clamped.
    let s = Stepper::new(with(1e-6, 1e-9, 0.5, 2.0), 0.0, Vector1::new(1.0)).unwrap();
    assert_eq!(s.next_h(), 0.5);
}

/// The sizes the simulator uses (N = 19, 26) on decoupled linear decays.
#[test]
fn large_state_sizes() {
    fn check<const N: usize>() {
        let lam = SVector::<f64, N>::from_fn(|i, _| 0.1 + 0.1 * i as f64);
        let s = integrate(
            dopri(1e-10),
            SVector::<f64, N>::repeat(1.0),
            5.0,
            |_t, y| -lam.component_mul(y),
        );
        let exact = lam.map(|l| (-5.0 * l).exp());
        let err = (s.y() - exact).amax();
        assert!(err < 1e-9, "N = {N}: error {err}");
        let rk = integrate(
            Method::Rk4 { h: 0.01 },
            SVector::<f64, N>::repeat(1.0),
            5.0,
            |_t, y| -lam.component_mul(y),
        );
        assert!((rk.y() - exact).amax() < 1e-9);
    }
    check::<19>();
    check::<26>();
}

/// A damped planar oscillator whose (x, y) and (vx, vy) turn together under a rotation of the
/// plane, plus a component that does not: the problem is invariant under the turn.
fn planar(_t: f64, s: &SVector<f64, 5>) -> SVector<f64, 5> {
    let (x, y, vx, vy, z) = (s[0], s[1], s[2], s[3], s[4]);
    // A radial spring stiffening with the radius: not separable into x and y alone.
    let k = 1.0 + x * x + y * y;
    SVector::from([vx, vy, -k * x - 0.1 * vx, -k * y - 0.1 * vy, -0.5 * z])
}

fn turned(s: &SVector<f64, 5>, a: f64) -> SVector<f64, 5> {
    let (sn, cs) = a.sin_cos();
    SVector::from([
        cs * s[0] - sn * s[1],
        sn * s[0] + cs * s[1],
        cs * s[2] - sn * s[3],
        sn * s[2] + cs * s[3],
        s[4],
    ])
}

fn planar_run(y0: SVector<f64, 5>, pairs: bool) -> Stepper<5> {
    const PAIRS: crate::state::TurnPairs = &[(0, 1), (2, 3)];
    let mut s = Stepper::new(dopri(1e-6), 0.0, y0).unwrap();
    if pairs {
        s = s.with_turn_pairs(PAIRS).unwrap();
    }
    let mut rhs = planar;
    while s.t() < 20.0 {
        s.step(&mut rhs, 20.0).unwrap();
    }
    s
}

#[test]
fn turn_pairs_make_the_steps_independent_of_the_turn() {
    let y0 = SVector::from([1.3, 0.0, 0.0, 0.4, 1.0]);
    let base = planar_run(y0, true);
    let (mut same, mut differ) = (0, 0);
    for k in 1..12 {
        let a = 0.37 * k as f64;
        let with = planar_run(turned(&y0, a), true);
        // The same step sequence, so the same answer turned, to rounding.
        assert_eq!(
            with.counters().n_accepted,
            base.counters().n_accepted,
            "turn {a}"
        );
        assert_eq!(with.counters().n_rhs, base.counters().n_rhs, "turn {a}");
        let back = turned(with.y(), -a);
        assert!(
            (back - base.y()).norm() < 1e-12,
            "turn {a}: {}",
            (back - base.y()).norm()
        );
        // Per-component sizes see the turn: the step sequence changes with it.
        let without = planar_run(turned(&y0, a), false);
        if without.counters().n_rhs == planar_run(y0, false).counters().n_rhs {
            same += 1;
        } else {
            differ += 1;
        }
    }
    assert!(differ > 0, "the check must be able to fail ({same} same)");
}

#[test]
fn turn_pairs_with_a_zero_partner_step_as_without_pairs_bit_for_bit() {
    // Along the x axis (y = vy = 0 throughout) a pair's length is the nonzero component's size.
    let y0 = SVector::from([1.3, 0.0, 0.4, 0.0, 1.0]);
    let (with, without) = (planar_run(y0, true), planar_run(y0, false));
    assert_eq!(with.y(), without.y());
    assert_eq!(with.counters().n_rhs, without.counters().n_rhs);
}

#[test]
fn turn_pairs_are_checked() {
    let s = || Stepper::new(dopri(1e-6), 0.0, SVector::<f64, 3>::zeros()).unwrap();
    assert!(s().with_turn_pairs(&[(0, 3)]).is_err());
    assert!(s().with_turn_pairs(&[(1, 1)]).is_err());
    assert!(s().with_turn_pairs(&[(0, 1), (1, 2)]).is_err());
    let scaled = s()
        .with_atol_scale(&SVector::from([1.0, 2.0, 1.0]))
        .unwrap();
    assert!(
        Stepper::new(Method::dopri5(1e-6, true), 0.0, SVector::<f64, 3>::zeros())
            .unwrap()
            .with_atol_scale(&SVector::from([1.0, 2.0, 1.0]))
            .unwrap()
            .with_turn_pairs(&[(0, 1)])
            .is_err()
    );
    assert!(scaled.with_turn_pairs(&[(0, 2)]).is_ok());
}

/// DOPRI5 checks neither k6 nor k7 itself: a non-finite k6 shows in y_new and a non-finite
/// k7 in the error norm. Each is rejected as a non-finite trial (retried at h * 0.2, not at
/// the error test's h / 5: at h = 0.1 the two differ in the last bit), in the same
/// evaluations as when every stage was checked.
#[test]
fn unchecked_stages_show_in_y_new_and_err() {
    let h = 0.1;
    // The first step's evaluations: f(t0), then k2..k7 (calls 2 to 7).
    for (bad_call, n_rhs) in [(6, 1 + 5 + 6), (7, 1 + 6 + 6)] {
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            for component in 0..2 {
                let mut calls = 0;
                let mut rhs = |_t: f64, y: &Vector2<f64>| {
                    calls += 1;
                    let mut f = Vector2::new(y[1], -y[0]);
                    if calls == bad_call {
                        f[component] = bad;
                    }
                    f
                };
                let mut s = Stepper::new(fixed_dopri(h), 0.0, Vector2::new(1.0, 0.0)).unwrap();
                s.step(&mut rhs, 1.0).unwrap();
                let what = format!("call {bad_call}, {bad} in component {component}");
                assert_eq!(s.t(), h * 0.2, "{what}");
                assert_ne!(s.t(), h / 5.0, "{what}");
                assert_eq!(s.counters().n_rejected, 1, "{what}");
                assert_eq!(s.counters().n_rhs, n_rhs, "{what}");
                assert!(all_finite(s.y()), "{what}");
            }
        }
    }
    // A huge but finite k7 (an error norm that overflows to infinity) is the error test's
    // rejection, retried at h / 5.
    let mut calls = 0;
    let mut rhs = |_t: f64, y: &Vector1<f64>| {
        calls += 1;
        Vector1::new(if calls == 7 { 1e300 } else { -y[0] })
    };
    let mut s = Stepper::new(fixed_dopri(h), 0.0, Vector1::new(1.0)).unwrap();
    s.step(&mut rhs, 1.0).unwrap();
    assert_eq!(s.t(), h / 5.0);
    assert_eq!(s.counters().n_rejected, 1);
}

/// The dense output forms its coefficients from the stages the accepted trial left in the
/// stepper: after rejected trials it is bit for bit that of the same step taken at once.
#[test]
fn dense_output_after_rejected_trials_is_the_accepted_steps() {
    let method = |h_init| Method::Dopri5 {
        rtol: 1e-8,
        atol: 1e-8,
        h_max: 10.0,
        h_init,
        scale_atol: false,
    };
    let y0 = Vector2::new(1.0, 0.0);
    let mut a = Stepper::new(method(2.0), 0.0, y0).unwrap();
    a.step(&mut oscillator, 100.0).unwrap();
    assert!(a.counters().n_rejected > 0);
    let mut b = Stepper::new(method(a.last_h()), 0.0, y0).unwrap();
    b.step(&mut oscillator, 100.0).unwrap();
    assert_eq!(b.counters().n_rejected, 0);
    assert_eq!((a.t(), a.y()), (b.t(), b.y()));
    for theta in [0.1, 0.25, 0.5, 0.75, 0.9] {
        let t = theta * a.t();
        assert_eq!(a.dense(t), b.dense(t), "theta = {theta}");
    }
}

/// A successful step's last evaluation is an `eval_end` at the accepted point, and every
/// `eval_end` is a trial's end point (DOPRI5 with rejected trials, RK4): what a caller that
/// keeps the by-products of `eval_end` only relies on.
#[test]
fn a_steps_last_evaluation_is_an_end_point_evaluation_at_the_accepted_point() {
    struct Recorder {
        calls: Vec<(bool, f64, Vector2<f64>)>,
    }
    impl Rhs<2> for Recorder {
        fn eval(&mut self, t: f64, y: &Vector2<f64>) -> Vector2<f64> {
            self.calls.push((false, t, *y));
            oscillator(t, y)
        }
        fn eval_end(&mut self, t: f64, y: &Vector2<f64>) -> Vector2<f64> {
            self.calls.push((true, t, *y));
            oscillator(t, y)
        }
    }
    let big_first_step = Method::Dopri5 {
        rtol: 1e-8,
        atol: 1e-8,
        h_max: 10.0,
        h_init: 2.0,
        scale_atol: false,
    };
    for method in [big_first_step, dopri(1e-6), Method::Rk4 { h: 0.1 }] {
        let mut s = Stepper::new(method, 0.0, Vector2::new(1.0, 0.0)).unwrap();
        let mut rhs = Recorder { calls: Vec::new() };
        let mut n_end = 0;
        while s.t() < 3.0 {
            rhs.calls.clear();
            s.step(&mut rhs, 3.0).unwrap();
            let &(end, t, y) = rhs.calls.last().unwrap();
            assert!(end, "{method:?}: the last evaluation is not an eval_end");
            assert_eq!((t, y), (s.t(), *s.y()), "{method:?}");
            // Each trial evaluates its end point once, through eval_end, after its stages.
            n_end += rhs.calls.iter().filter(|c| c.0).count() as u64;
        }
        let c = s.counters();
        assert_eq!(n_end, c.n_accepted + c.n_rejected, "{method:?}");
        if method == big_first_step {
            assert!(c.n_rejected > 0);
        }
    }
}
