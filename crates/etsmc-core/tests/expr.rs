//! Tests of the expression compiler and evaluator (`etsmc_core::expr`).
#![cfg(feature = "sim")]

use std::f64::consts::{E, PI};

use etsmc_core::expr::math as m;
use etsmc_core::expr::{ExprError, ExprId, ExprSet};

// ---------------------------------------------------------------------------------------
// Helpers

fn defs(list: &[(&str, &str)]) -> Vec<(String, String)> {
    list.iter()
        .map(|&(n, s)| (n.to_string(), s.to_string()))
        .collect()
}

/// Compiles one expression in a fresh set of dimension `m`.
fn compile(m: usize, src: &str) -> (ExprSet, ExprId) {
    let mut set = ExprSet::new(m, &[]).unwrap();
    let id = set.add("f", src).unwrap_or_else(|e| panic!("{src:?}: {e}"));
    (set, id)
}

/// Prepares the slots at `t` and evaluates `id` at `(t, x)`.
fn eval(set: &ExprSet, id: ExprId, t: f64, x: &[f64]) -> f64 {
    let mut slots = vec![0.0; set.time_slots()];
    set.prepare(t, &mut slots);
    set.eval(id, t, x, &slots)
}

/// Exact agreement, or both NaN.
fn same(got: f64, want: f64) -> bool {
    (got.is_nan() && want.is_nan()) || got.to_bits() == want.to_bits()
}

/// Agreement to a relative 1e-12 (or both NaN, or equal infinities).
fn close(got: f64, want: f64) -> bool {
    (got.is_nan() && want.is_nan())
        || got == want
        || (got - want).abs() <= 1e-12 * (1.0 + want.abs())
}

/// `n` evenly spaced points in `[lo, hi]`.
fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect()
}

/// 50 points in `[lo, hi]` plus zero, both infinities and NaN.
fn points(lo: f64, hi: f64) -> Vec<f64> {
    let mut p = grid(lo, hi, 50);
    p.extend([0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN]);
    p
}

fn err(m: usize, definitions: &[(&str, &str)], src: &str) -> ExprError {
    let mut set = ExprSet::new(m, &defs(definitions)).unwrap();
    match set.add("f", src) {
        Ok(_) => panic!("{src:?} compiled"),
        Err(e) => e,
    }
}

fn assert_err(e: &ExprError, field: &str, column: usize, needle: &str) {
    assert_eq!(e.field, field, "{e}");
    assert_eq!(e.column, column, "{e}");
    assert!(e.message.contains(needle), "{e:?} lacks {needle:?}");
}

// ---------------------------------------------------------------------------------------
// Functions and operators against f64 arithmetic and `etsmc_core::expr::math` (the
// elementary functions' accuracy is measured against mpmath in tests/test_ulp.py)

type Unary = (&'static str, fn(f64) -> f64, f64, f64);

fn sign(v: f64) -> f64 {
    if v.is_nan() {
        f64::NAN
    } else if v == 0.0 {
        0.0
    } else {
        v.signum()
    }
}

const UNARY: [Unary; 17] = [
    ("sin", m::sin, -7.0, 7.0),
    ("cos", m::cos, -7.0, 7.0),
    ("tan", m::tan, -3.0, 3.0),
    ("asin", m::asin, -1.25, 1.25),
    ("acos", m::acos, -1.25, 1.25),
    ("atan", m::atan, -20.0, 20.0),
    ("sinh", m::sinh, -5.0, 5.0),
    ("cosh", m::cosh, -5.0, 5.0),
    ("tanh", m::tanh, -5.0, 5.0),
    ("exp", m::exp, -30.0, 30.0),
    ("log", m::ln, -0.5, 10.0),
    ("sqrt", f64::sqrt, -0.5, 10.0),
    ("cbrt", m::cbrt, -27.0, 27.0),
    ("abs", f64::abs, -5.0, 5.0),
    ("sign", sign, -5.0, 5.0),
    ("floor", f64::floor, -5.0, 5.0),
    ("ceil", f64::ceil, -5.0, 5.0),
];

#[test]
fn unary_functions_of_x_match_f64() {
    for (name, f, lo, hi) in UNARY {
        let (set, id) = compile(1, &format!("{name}(x)"));
        let mut pts = points(lo, hi);
        pts.extend([-1.0, 1.0]);
        for v in pts {
            let got = eval(&set, id, 0.0, &[v]);
            assert!(same(got, f(v)), "{name}({v}) = {got}, want {}", f(v));
        }
    }
}

#[test]
fn unary_functions_of_t_match_f64() {
    for (name, f, lo, hi) in UNARY {
        let (set, id) = compile(1, &format!("{name}(t)"));
        assert!(set.is_time_only(id));
        assert_eq!(set.time_slots(), 1);
        for v in points(lo, hi) {
            let got = eval(&set, id, v, &[0.0]);
            assert!(same(got, f(v)), "{name}(t = {v}) = {got}");
        }
    }
}

#[test]
fn unary_functions_of_literals_fold_to_f64() {
    for (name, f, lo, hi) in UNARY {
        for v in grid(lo, hi, 50) {
            let (set, id) = compile(1, &format!("{name}({v:?})"));
            let got = set.constant(id).unwrap();
            assert!(same(got, f(v)), "{name}({v:?}) folded to {got}");
            assert!(same(set.eval(id, 0.0, &[0.0], &[]), got));
        }
    }
}

#[test]
fn sign_of_zero_is_zero_and_cbrt_is_real() {
    let (set, id) = compile(1, "sign(x)");
    assert_eq!(eval(&set, id, 0.0, &[0.0]), 0.0);
    assert_eq!(eval(&set, id, 0.0, &[-0.0]), 0.0);
    assert_eq!(eval(&set, id, 0.0, &[-2.0]), -1.0);
    let (set, id) = compile(1, "cbrt(x)");
    assert_eq!(eval(&set, id, 0.0, &[-8.0]), -2.0);
    let (set, id) = compile(1, "log(x)");
    assert_eq!(eval(&set, id, 0.0, &[E]), 1.0);
    assert_eq!(eval(&set, id, 0.0, &[0.0]), f64::NEG_INFINITY);
}

/// A function of two reals.
type Fn2 = fn(f64, f64) -> f64;
/// A boxed function of `(t, x)`.
type Closure = Box<dyn Fn(f64, f64) -> f64>;

type Binary = (&'static str, Fn2);

const BINARY: [Binary; 12] = [
    ("{a} + {b}", |a, b| a + b),
    ("{a} - {b}", |a, b| a - b),
    ("{a} * {b}", |a, b| a * b),
    ("{a} / {b}", |a, b| a / b),
    ("{a} ^ {b}", m::pow),
    ("{a} ** {b}", m::pow),
    ("pow({a}, {b})", m::pow),
    ("atan2({a}, {b})", m::atan2),
    ("min({a}, {b})", f64::min),
    ("max({a}, {b})", f64::max),
    // Operand evaluation order must not matter (the right one is deeper here).
    ("{a} - sin({b}) * cos({b}) + {b} * 0", |a, b| {
        a - m::sin(b) * m::cos(b) + b * 0.0
    }),
    ("({a}) / (exp(-{b}) * cos({b}) + sin({b}) * {b})", |a, b| {
        a / (m::exp(-b) * m::cos(b) + m::sin(b) * b)
    }),
];

fn pairs() -> Vec<(f64, f64)> {
    let vals = [-3.5, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 3.0];
    let mut p: Vec<(f64, f64)> = vals
        .iter()
        .flat_map(|&a| vals.iter().map(move |&b| (a, b)))
        .collect();
    let odd = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -0.0];
    p.extend(odd.iter().flat_map(|&a| [(a, 1.5), (1.5, a), (a, a)]));
    p
}

#[test]
fn binary_operations_of_x_match_f64() {
    for (pattern, f) in BINARY {
        let src = pattern.replace("{a}", "x[0]").replace("{b}", "x[1]");
        let (set, id) = compile(2, &src);
        for (a, b) in pairs() {
            let got = eval(&set, id, 0.0, &[a, b]);
            assert!(same(got, f(a, b)), "{src} at ({a}, {b}) = {got}");
        }
    }
}

#[test]
fn binary_operations_of_t_and_x_match_f64() {
    for (pattern, f) in BINARY {
        for (a_src, b_src) in [("t", "x"), ("x", "t"), ("t", "(2*t)")] {
            let src = pattern.replace("{a}", a_src).replace("{b}", b_src);
            let (set, id) = compile(1, &src);
            for (a, b) in pairs() {
                let (t, x, want) = match (a_src, b_src) {
                    ("t", "x") => (a, b, f(a, b)),
                    ("x", "t") => (b, a, f(a, b)),
                    _ => (a, 0.0, f(a, 2.0 * a)),
                };
                let got = eval(&set, id, t, &[x]);
                assert!(same(got, want), "{src} at t={t}, x={x}: {got} vs {want}");
            }
        }
    }
}

#[test]
fn binary_operations_of_literals_fold() {
    for (pattern, f) in BINARY {
        for (a, b) in pairs()
            .into_iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
        {
            let src = pattern
                .replace("{a}", &format!("({a:?})"))
                .replace("{b}", &format!("({b:?})"));
            let (set, id) = compile(1, &src);
            let got = set.constant(id).unwrap();
            assert!(same(got, f(a, b)), "{src} = {got}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Precedence and associativity

#[test]
fn precedence_and_associativity() {
    let cases: &[(&str, f64)] = &[
        ("2^3^2", 512.0),
        ("2**3**2", 512.0),
        ("-2^2", -4.0),
        ("-2**2", -4.0),
        ("(-2)^2", 4.0),
        ("2^-1", 0.5),
        ("2^-1^2", 0.5),
        ("2*3+4", 10.0),
        ("2+3*4", 14.0),
        ("(2+3)*4", 20.0),
        ("8/4/2", 1.0),
        ("2/4*8", 4.0),
        ("1-2-3", -4.0),
        ("1-(2-3)", 2.0),
        ("2**3", 8.0),
        ("2^3*2", 16.0),
        ("2*3^2", 18.0),
        ("-3*-2", 6.0),
        ("2*-3", -6.0),
        ("--3", 3.0),
        ("+3", 3.0),
        ("-+-3", 3.0),
        ("2 - -2", 4.0),
        ("1e-4 * 1e4", 1.0),
        (".5 + .5", 1.0),
        ("2.5E1", 25.0),
        (" \t2 *\n 3 ", 6.0),
        ("((((7))))", 7.0),
        ("pi", PI),
        ("e", E),
        ("2*pi", 2.0 * PI),
        ("e^2", 7.38905609893065),
        ("1/0", f64::INFINITY),
        ("-1/0", f64::NEG_INFINITY),
    ];
    for &(src, want) in cases {
        let (set, id) = compile(1, src);
        let got = set
            .constant(id)
            .unwrap_or_else(|| panic!("{src} not constant"));
        assert!(close(got, want), "{src} = {got}, want {want}");
        assert!(close(eval(&set, id, 0.0, &[0.0]), want));
    }
    let (set, id) = compile(1, "0/0");
    assert!(set.constant(id).unwrap().is_nan());
}

#[test]
fn precedence_with_variables() {
    let cases: &[(&str, Fn2)] = &[
        ("-x", |_, x| -x),
        ("+x", |_, x| x),
        ("-x^2", |_, x| -(x * x)),
        ("(-x)^2", |_, x| x * x),
        ("2^-x", |_, x| m::pow(2f64, -x)),
        ("x^2^-1", |_, x| m::pow(x, 0.5)),
        ("-x*t", |t, x| -x * t),
        ("t - x - 1", |t, x| t - x - 1.0),
        ("t / x / 2", |t, x| t / x / 2.0),
        ("x - t*x + t^2", |t, x| x - t * x + t * t),
        ("-t^2 + x", |t, x| -(t * t) + x),
        ("x[0]", |_, x| x),
    ];
    for &(src, f) in cases {
        let (set, id) = compile(1, src);
        for t in [-2.0, -0.5, 0.0, 1.5, 3.0] {
            for x in [-3.0, -1.0, 0.25, 2.0] {
                let got = eval(&set, id, t, &[x]);
                assert!(close(got, f(t, x)), "{src} at t={t}, x={x}: {got}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// The paper's expressions

fn check_against(set: &ExprSet, id: ExprId, m: usize, f: impl Fn(f64, &[f64]) -> f64) {
    let mut slots = vec![0.0; set.time_slots()];
    for t in grid(0.0, 20.0, 41) {
        set.prepare(t, &mut slots);
        for k in 0..25 {
            let x: Vec<f64> = (0..m)
                .map(|j| -3.0 + 6.0 * ((k * (j + 2) + j) % 25) as f64 / 24.0)
                .collect();
            let got = set.eval(id, t, &x, &slots);
            let want = f(t, &x);
            assert!(close(got, want), "t={t}, x={x:?}: {got} vs {want}");
        }
    }
}

#[test]
fn paper_expressions_match_closures() {
    let u0 = |t: f64| 2.0 * m::cos(0.1 * PI * t) / (1.0 + m::exp(-t));
    let mut set = ExprSet::new(1, &defs(&[("u0", "2*cos(0.1*pi*t)/(1 + exp(-t))")])).unwrap();
    let cases: Vec<(&str, Closure)> = vec![
        (
            "u0*cos(t) + 0.2*sin(x)",
            Box::new(move |t, x| u0(t) * m::cos(t) + 0.2 * m::sin(x)),
        ),
        (
            "2*cos(0.1*pi*t)/(1 + exp(-t))*cos(t) + 0.2*sin(x)",
            Box::new(move |t, x| u0(t) * m::cos(t) + 0.2 * m::sin(x)),
        ),
        (
            "0.1*cbrt(sin(x)) + cos(2*pi*t)^2 + exp(-t)",
            Box::new(|t, x| {
                0.1 * m::cbrt(m::sin(x)) + m::pow(m::cos(2.0 * PI * t), 2.0) + m::exp(-t)
            }),
        ),
        (
            "0.1*sin(x) + cos(2*pi*t)",
            Box::new(|t, x| 0.1 * m::sin(x) + m::cos(2.0 * PI * t)),
        ),
        (
            "-x*cos(t) - sin(x) - cos(x)",
            Box::new(|t, x| -x * m::cos(t) - m::sin(x) - m::cos(x)),
        ),
        (
            "sin(x) + cos(exp(-x*t))",
            Box::new(|t, x| m::sin(x) + m::cos(m::exp(-x * t))),
        ),
        (
            "0.3*sin(pi^2*t^2)",
            Box::new(|t, _| 0.3 * m::sin(PI * PI * t * t)),
        ),
    ];
    let ids: Vec<ExprId> = cases
        .iter()
        .enumerate()
        .map(|(i, (src, _))| {
            set.add(&format!("followers[{i}].dynamics[0]"), src)
                .unwrap()
        })
        .collect();
    for ((_, f), &id) in cases.iter().zip(&ids) {
        check_against(&set, id, 1, |t, x| f(t, x[0]));
    }
    // The definition and its written-out form are the same expression.
    let mut slots = vec![0.0; set.time_slots()];
    set.prepare(1.3, &mut slots);
    assert_eq!(
        set.eval(ids[0], 1.3, &[0.4], &slots),
        set.eval(ids[1], 1.3, &[0.4], &slots)
    );
}

#[test]
fn two_dimensional_state() {
    let mut set = ExprSet::new(2, &defs(&[("k", "0.5 + 0.1*x[0]")])).unwrap();
    let a = set
        .add("a", "x[1]*cos(t) - k*x[0]^3 + sin(x[0]*x[1])")
        .unwrap();
    let b = set
        .add("b", "atan2(x[1], x[0]) + max(x[0], x[1]) * exp(-t)")
        .unwrap();
    check_against(&set, a, 2, |t, x| {
        x[1] * m::cos(t) - (0.5 + 0.1 * x[0]) * m::pow(x[0], 3.0) + m::sin(x[0] * x[1])
    });
    check_against(&set, b, 2, |t, x| {
        m::atan2(x[1], x[0]) + x[0].max(x[1]) * m::exp(-t)
    });
}

#[test]
fn non_finite_inputs_propagate() {
    let (set, id) = compile(1, "sin(x) + t");
    assert!(eval(&set, id, 0.0, &[f64::NAN]).is_nan());
    assert!(eval(&set, id, 0.0, &[f64::INFINITY]).is_nan());
    assert_eq!(eval(&set, id, f64::INFINITY, &[1.0]), f64::INFINITY);
    let (set, id) = compile(1, "exp(-x) * cos(t)");
    assert_eq!(eval(&set, id, 0.0, &[f64::INFINITY]), 0.0);
    assert!(eval(&set, id, f64::NAN, &[1.0]).is_nan());
}

// ---------------------------------------------------------------------------------------
// Time-only hoisting

#[test]
fn shared_time_only_subexpressions_are_computed_once() {
    let mut set = ExprSet::new(1, &[]).unwrap();
    let sources = [
        "0.1*sin(x) + cos(2*pi*t)",
        "x*cos(2*pi*t)",
        "cos(2*pi*t) - x^2",
        "exp(x) / cos( 2 * pi * t )",
    ];
    let ids: Vec<ExprId> = sources.iter().map(|s| set.add("f", s).unwrap()).collect();
    assert_eq!(set.time_slots(), 1);
    assert!(set.time_slots() < sources.len());
    let mut slots = vec![0.0; 1];
    for t in grid(0.0, 3.0, 13) {
        set.prepare(t, &mut slots);
        let c = m::cos(2.0 * PI * t);
        assert_eq!(slots[0], c);
        for x in grid(-2.0, 2.0, 9) {
            let want = [
                0.1 * m::sin(x) + c,
                x * c,
                c - m::pow(x, 2.0),
                m::exp(x) / c,
            ];
            for (&id, w) in ids.iter().zip(want) {
                assert!(close(set.eval(id, t, &[x], &slots), w));
            }
        }
    }
    // A larger time-only expression reuses the existing slot in its own program.
    let id = set
        .add("g", "0.1*cbrt(sin(x)) + cos(2*pi*t)^2 + exp(-t)")
        .unwrap();
    assert_eq!(set.time_slots(), 3);
    check_against(&set, id, 1, |t, x| {
        0.1 * m::cbrt(m::sin(x[0])) + m::pow(m::cos(2.0 * PI * t), 2.0) + m::exp(-t)
    });
}

#[test]
fn definitions_are_shared_between_expressions() {
    let mut set = ExprSet::new(1, &defs(&[("d", "0.5*sin(3*t) + 1"), ("unused", "x")])).unwrap();
    for i in 0..10 {
        set.add(&format!("followers[{i}]"), &format!("{i}*x + d"))
            .unwrap();
    }
    set.add("leader", "d").unwrap();
    assert_eq!(set.time_slots(), 1);
}

#[test]
fn time_only_and_constant_classification() {
    let mut set = ExprSet::new(1, &[]).unwrap();
    let a = set.add("a", "0.3*sin(pi^2*t^2)").unwrap();
    let b = set.add("b", "sin(x)+t").unwrap();
    let c = set.add("c", "2*pi").unwrap();
    let d = set.add("d", "t").unwrap();
    let e = set.add("e", "x - x").unwrap();
    assert!(set.is_time_only(a));
    assert_eq!(set.constant(a), None);
    assert!(!set.is_time_only(b));
    assert_eq!(set.constant(b), None);
    assert_eq!(set.constant(c), Some(2.0 * PI));
    assert!(set.is_time_only(c));
    assert!(set.is_time_only(d));
    assert!(!set.is_time_only(e));
    assert_eq!(set.constant(e), None);
    assert_eq!(set.time_slots(), 2);
    let mut slots = [0.0; 2];
    set.prepare(0.7, &mut slots);
    assert_eq!(slots[0], 0.3 * m::sin(PI * PI * m::pow(0.7f64, 2.0)));
    assert_eq!(set.eval(a, 0.7, &[5.0], &slots), slots[0]);
    assert_eq!(set.eval(b, 0.7, &[5.0], &slots), m::sin(5f64) + 0.7);
    assert_eq!(set.eval(c, 0.7, &[5.0], &slots), 2.0 * PI);
    assert_eq!(set.eval(d, 0.7, &[5.0], &slots), slots[1]);
    assert_eq!(slots[1], 0.7);
}

#[test]
fn deep_trees_use_a_small_stack() {
    // g(k) = g(k-1) / (g(k-1) + 1): balanced, so the stack grows by one per level.
    let mut src = String::from("sin(x)");
    for _ in 0..10 {
        src = format!("({src}) / (({src}) + 1)");
    }
    let (set, id) = compile(1, &src);
    for x in grid(-3.0, 3.0, 25) {
        let mut g = m::sin(x);
        for _ in 0..10 {
            g = g / (g + 1.0);
        }
        assert!(same(eval(&set, id, 0.0, &[x]), g));
    }
}

#[test]
fn long_chains_compile() {
    let src = vec!["x"; 20_000].join(" + ");
    let (set, id) = compile(1, &src);
    assert_eq!(eval(&set, id, 0.0, &[1.5]), 30_000.0);
    let src = format!("{}1{}", "(x + ".repeat(150), ")".repeat(150));
    let (set, id) = compile(1, &src);
    assert_eq!(eval(&set, id, 0.0, &[2.0]), 301.0);
    // A chain of 500 definitions, each using the previous one.
    let mut list = vec![("d0".to_string(), "x".to_string())];
    for i in 1..500 {
        list.push((format!("d{i}"), format!("d{} + 1", i - 1)));
    }
    list.reverse();
    let mut set = ExprSet::new(1, &list).unwrap();
    let id = set.add("f", "d499").unwrap();
    assert_eq!(eval(&set, id, 0.0, &[0.5]), 499.5);
}

#[test]
fn exponential_inlining_is_an_error_not_a_hang() {
    let mut list = vec![("a0".to_string(), "x".to_string())];
    let mut tlist = vec![("b0".to_string(), "t".to_string())];
    for i in 1..=40 {
        list.push((format!("a{i}"), format!("a{0}*a{0} + x", i - 1)));
        tlist.push((format!("b{i}"), format!("sin(b{0})*b{0}", i - 1)));
    }
    list.extend(tlist);
    let mut set = ExprSet::new(1, &list).unwrap();
    let e = set.add("f", "a40").unwrap_err();
    assert_err(&e, "f", 1, "too large");
    let e = set.add("g", "b40 + x").unwrap_err();
    assert_err(&e, "g", 1, "too large");
    assert_eq!(set.time_slots(), 0);
    let id = set.add("h", "a3 + b3").unwrap();
    assert!(set.time_slots() >= 1);
    let a3 = |x: f64| {
        let a1 = x * x + x;
        let a2 = a1 * a1 + x;
        a2 * a2 + x
    };
    let b3 = |t: f64| {
        let b1 = m::sin(t) * t;
        let b2 = m::sin(b1) * b1;
        m::sin(b2) * b2
    };
    check_against(&set, id, 1, |t, x| a3(x[0]) + b3(t));
}

// ---------------------------------------------------------------------------------------
// Errors

#[test]
fn unknown_names() {
    let e = err(1, &[], "sin(x) + foo");
    assert_err(&e, "f", 10, "unknown name `foo`");
    assert_eq!(e.to_string(), "f: unknown name `foo` at column 10");
    assert_err(&err(1, &[], "bar(x)"), "f", 1, "unknown function `bar`");
    assert_err(
        &err(1, &[("u", "1")], "2*u(x)"),
        "f",
        3,
        "`u` is not a function",
    );
    assert_err(&err(1, &[], "t(2)"), "f", 1, "`t` is not a function");
    assert_err(&err(1, &[], "X + 1"), "f", 1, "unknown name `X`");
    assert_err(&err(1, &[], "1 + sin"), "f", 5, "parentheses");
}

#[test]
fn unbalanced_parentheses() {
    assert_err(&err(1, &[], "sin(x"), "f", 4, "unbalanced parentheses");
    assert_err(&err(1, &[], "(1 + (2*x)"), "f", 1, "unbalanced parentheses");
    assert_err(&err(1, &[], "(1 + 2))"), "f", 8, "unbalanced parentheses");
    assert_err(&err(1, &[], ")"), "f", 1, "unexpected `)`");
    assert_err(&err(1, &[], "()"), "f", 2, "unexpected `)`");
    assert_err(&err(2, &[], "x[0"), "f", 2, "unbalanced brackets");
    assert_err(&err(2, &[], "x[0 1]"), "f", 5, "expected `]`");
}

#[test]
fn wrong_arity() {
    assert_err(
        &err(1, &[], "atan2(x)"),
        "f",
        1,
        "takes 2 arguments, found 1",
    );
    assert_err(
        &err(1, &[], "1 + sin(x, t)"),
        "f",
        5,
        "takes 1 argument, found 2",
    );
    assert_err(&err(1, &[], "max()"), "f", 1, "takes 2 arguments, found 0");
    assert_err(&err(1, &[], "pow(1, 2, 3)"), "f", 1, "found 3");
}

#[test]
fn state_misuse() {
    assert_err(&err(2, &[], "x[2]"), "f", 3, "out of range");
    assert_err(&err(2, &[], "x[0] + x[17]"), "f", 10, "out of range");
    assert_err(&err(1, &[], "x[1]"), "f", 3, "scalar");
    assert_err(&err(2, &[], "1 + x"), "f", 5, "needs an index");
    assert_err(&err(0, &[], "x"), "f", 1, "dimension 0");
    assert_err(&err(2, &[], "x[1.5]"), "f", 3, "integer literal");
    assert_err(&err(2, &[], "x[-1]"), "f", 3, "integer literal");
    assert_err(&err(2, &[], "x[t]"), "f", 3, "integer literal");
    assert_err(&err(2, &[], "x[]"), "f", 3, "integer literal");
    let (set, id) = compile(1, "x[0] + x");
    assert_eq!(eval(&set, id, 0.0, &[2.0]), 4.0);
    let (set, id) = compile(3, "x[2] - x[0]");
    assert_eq!(eval(&set, id, 0.0, &[1.0, 5.0, 7.0]), 6.0);
}

#[test]
fn syntax_errors() {
    assert_err(&err(1, &[], "1 +"), "f", 4, "unexpected end");
    assert_err(&err(1, &[], "1 + "), "f", 5, "unexpected end");
    assert_err(&err(1, &[], "2 $ 3"), "f", 3, "unexpected character `$`");
    assert_err(
        &err(1, &[], "sin(x) + ü"),
        "f",
        10,
        "unexpected character `ü`",
    );
    assert_err(&err(1, &[], "2 3"), "f", 3, "unexpected `3`");
    assert_err(&err(1, &[], "2x"), "f", 2, "unexpected `x`");
    assert_err(&err(1, &[], "* 2"), "f", 1, "unexpected `*`");
    assert_err(&err(1, &[], "2 ^ ^ 3"), "f", 5, "unexpected `^`");
    assert_err(&err(1, &[], "1,2"), "f", 2, "unexpected `,`");
    assert_err(&err(1, &[], "sin(x 2)"), "f", 7, "unexpected `2`");
    assert_err(&err(1, &[], "3 * 1e+"), "f", 5, "malformed number");
    assert_err(&err(1, &[], "1 + ."), "f", 5, "unexpected character `.`");
    assert_err(&err(1, &[], ""), "f", 1, "empty expression");
    assert_err(&err(1, &[], "  \t "), "f", 1, "empty expression");
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let deep = format!("{}1{}", "(".repeat(1000), ")".repeat(1000));
    assert_err(&err(1, &[], &deep), "f", 201, "nested too deeply");
    let deep = format!("{}x", "-".repeat(1000));
    assert_err(&err(1, &[], &deep), "f", 201, "nested too deeply");
    let deep = format!("{}2", "2^".repeat(1000));
    assert!(err(1, &[], &deep).message.contains("nested too deeply"));
    let deep = format!("{}x{}", "sin(".repeat(1000), ")".repeat(1000));
    assert!(err(1, &[], &deep).message.contains("nested too deeply"));
    // Just under the limit is fine.
    let ok = format!("{}x{}", "(".repeat(190), ")".repeat(190));
    let (set, id) = compile(1, &ok);
    assert_eq!(eval(&set, id, 0.0, &[3.0]), 3.0);
}

#[test]
fn definition_errors() {
    let e = ExprSet::new(1, &defs(&[("a", "b"), ("b", "a")])).unwrap_err();
    assert_err(&e, "definitions.b", 1, "cyclic definitions: a -> b -> a");
    let e = ExprSet::new(1, &defs(&[("a", "2*a")])).unwrap_err();
    assert_err(&e, "definitions.a", 3, "cyclic definitions: a -> a");
    let e = ExprSet::new(1, &defs(&[("u0", "sin(y)")])).unwrap_err();
    assert_err(&e, "definitions.u0", 5, "unknown name `y`");
    let e = ExprSet::new(1, &defs(&[("w", "x[1]")])).unwrap_err();
    assert_err(&e, "definitions.w", 3, "scalar");
    let e = ExprSet::new(1, &defs(&[("w", "")])).unwrap_err();
    assert_err(&e, "definitions.w", 1, "empty expression");
    for name in ["t", "x", "pi", "e", "sin", "atan2", "ceil"] {
        let e = ExprSet::new(1, &defs(&[(name, "1")])).unwrap_err();
        assert_err(&e, &format!("definitions.{name}"), 1, "collides");
    }
    for name in ["2a", "a b", "", "a-b", "é"] {
        let e = ExprSet::new(1, &defs(&[(name, "1")])).unwrap_err();
        assert_err(
            &e,
            &format!("definitions.{name}"),
            1,
            "invalid definition name",
        );
    }
    let e = ExprSet::new(1, &defs(&[("a", "1"), ("a", "2")])).unwrap_err();
    assert_err(&e, "definitions.a", 1, "duplicate");
    // Any order of declaration works; names are case-sensitive and may contain digits.
    let set = ExprSet::new(1, &defs(&[("A_1", "a2 * 2"), ("a2", "t + x"), ("Pi", "3")]));
    assert!(set.is_ok());
}

#[test]
fn error_type_traits() {
    let e = err(1, &[], "1 +");
    let boxed: Box<dyn std::error::Error> = Box::new(e.clone());
    assert_eq!(
        boxed.to_string(),
        "f: unexpected end of expression: expected a number, a name or `(` at column 4"
    );
    assert_eq!(e.clone(), e);
    fn send_sync<T: Send + Sync + Clone>() {}
    send_sync::<ExprSet>();
    send_sync::<ExprError>();
}
