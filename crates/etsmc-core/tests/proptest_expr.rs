//! Fuzzing the expression compiler (`etsmc_core::expr`) with proptest.
//!
//! * Token soups and arbitrary strings, as expressions and as definitions: compiling
//!   never panics, an error's column lies inside the source (or just past its end), and
//!   whatever compiles evaluates without panicking for any input, NaN and infinities too.
//! * Random well-formed expressions (over `t`, `x`, constants, definitions, every
//!   operator and function), printed either fully parenthesized or with the fewest
//!   parentheses the documented precedence allows: the compiled value equals the value
//!   of an independent tree-walking evaluator written here (NaN equal to NaN).
//!
//! The default case count is modest; run long with
//! `PROPTEST_CASES=100000 cargo test --release -p etsmc-core --all-features --test proptest_expr`.
#![cfg(feature = "sim")]

use std::f64::consts::{E as EULER, PI};
use std::fmt::Write as _;

use etsmc_core::expr::math as m;
use etsmc_core::expr::{ExprError, ExprSet};
use proptest::prelude::*;
use proptest::strategy::Union;
use proptest::test_runner::Config;

fn config() -> Config {
    // `Config::default()` takes the case count from `PROPTEST_CASES` (256 without it).
    Config {
        failure_persistence: None,
        ..Config::default()
    }
}

// ---------------------------------------------------------------------------------------
// An independent model of the grammar

#[derive(Clone, Copy, Debug)]
enum Op {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Clone, Copy, Debug)]
enum F1 {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Exp,
    Log,
    Sqrt,
    Cbrt,
    Abs,
    Sign,
    Floor,
    Ceil,
}

#[derive(Clone, Copy, Debug)]
enum F2 {
    Atan2,
    Min,
    Max,
    Pow,
}

#[derive(Clone, Debug)]
enum Expr {
    Num(f64),
    T,
    X(usize),
    Pi,
    Euler,
    Def(usize),
    Neg(Box<Expr>),
    Plus(Box<Expr>),
    Bin(Op, Box<Expr>, Box<Expr>),
    Call1(F1, Box<Expr>),
    Call2(F2, Box<Expr>, Box<Expr>),
}

const F1S: [(F1, &str); 17] = [
    (F1::Sin, "sin"),
    (F1::Cos, "cos"),
    (F1::Tan, "tan"),
    (F1::Asin, "asin"),
    (F1::Acos, "acos"),
    (F1::Atan, "atan"),
    (F1::Sinh, "sinh"),
    (F1::Cosh, "cosh"),
    (F1::Tanh, "tanh"),
    (F1::Exp, "exp"),
    (F1::Log, "log"),
    (F1::Sqrt, "sqrt"),
    (F1::Cbrt, "cbrt"),
    (F1::Abs, "abs"),
    (F1::Sign, "sign"),
    (F1::Floor, "floor"),
    (F1::Ceil, "ceil"),
];

const F2S: [(F2, &str); 4] = [
    (F2::Atan2, "atan2"),
    (F2::Min, "min"),
    (F2::Max, "max"),
    (F2::Pow, "pow"),
];

fn f1_name(f: F1) -> &'static str {
    F1S.iter().find(|(g, _)| *g as u8 == f as u8).unwrap().1
}

fn f2_name(f: F2) -> &'static str {
    F2S.iter().find(|(g, _)| *g as u8 == f as u8).unwrap().1
}

/// The documented semantics: IEEE arithmetic and the elementary functions of
/// `etsmc_core::expr::math` (for sqrt, abs, floor, ceil, min, max the `f64` methods), with
/// `sign(±0) = 0`, `sign(NaN) = NaN`.
fn apply1(f: F1, v: f64) -> f64 {
    match f {
        F1::Sin => m::sin(v),
        F1::Cos => m::cos(v),
        F1::Tan => m::tan(v),
        F1::Asin => m::asin(v),
        F1::Acos => m::acos(v),
        F1::Atan => m::atan(v),
        F1::Sinh => m::sinh(v),
        F1::Cosh => m::cosh(v),
        F1::Tanh => m::tanh(v),
        F1::Exp => m::exp(v),
        F1::Log => m::ln(v),
        F1::Sqrt => v.sqrt(),
        F1::Cbrt => m::cbrt(v),
        F1::Abs => v.abs(),
        F1::Sign => {
            if v.is_nan() {
                f64::NAN
            } else if v == 0.0 {
                0.0
            } else {
                v.signum()
            }
        }
        F1::Floor => v.floor(),
        F1::Ceil => v.ceil(),
    }
}

struct Env<'a> {
    t: f64,
    x: &'a [f64],
    defs: &'a [Expr],
}

fn eval(e: &Expr, env: &Env<'_>) -> f64 {
    match e {
        Expr::Num(v) => *v,
        Expr::T => env.t,
        Expr::X(j) => env.x[*j],
        Expr::Pi => PI,
        Expr::Euler => EULER,
        Expr::Def(j) => eval(&env.defs[*j], env),
        Expr::Neg(a) => -eval(a, env),
        Expr::Plus(a) => eval(a, env),
        Expr::Bin(op, a, b) => {
            let (a, b) = (eval(a, env), eval(b, env));
            match op {
                Op::Add => a + b,
                Op::Sub => a - b,
                Op::Mul => a * b,
                Op::Div => a / b,
                Op::Pow => m::pow(a, b),
            }
        }
        Expr::Call1(f, a) => apply1(*f, eval(a, env)),
        Expr::Call2(f, a, b) => {
            let (a, b) = (eval(a, env), eval(b, env));
            match f {
                F2::Atan2 => m::atan2(a, b),
                F2::Min => a.min(b),
                F2::Max => a.max(b),
                F2::Pow => m::pow(a, b),
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Printing: fully parenthesized, or with the fewest parentheses the precedence allows
// (`+ -` < `* /` < unary `- +` < `^`, which is right associative and whose exponent may
// carry a sign; the base of `^` is an atom, a call or a parenthesized expression).

#[derive(Clone, Copy, Debug)]
struct Style {
    minimal: bool,
    spaces: bool,
    /// `**` instead of `^`.
    stars: bool,
    /// `x[0]` instead of `x` when m = 1.
    indexed: bool,
}

fn precedence(e: &Expr) -> u8 {
    match e {
        Expr::Bin(Op::Add | Op::Sub, ..) => 1,
        Expr::Bin(Op::Mul | Op::Div, ..) => 2,
        Expr::Neg(_) | Expr::Plus(_) => 3,
        Expr::Bin(Op::Pow, ..) => 4,
        _ => 5,
    }
}

fn print(e: &Expr, m: usize, style: Style) -> String {
    let mut out = String::new();
    print_at(e, 0, m, style, &mut out);
    out
}

fn print_at(e: &Expr, min: u8, m: usize, s: Style, out: &mut String) {
    let paren = if s.minimal {
        precedence(e) < min
    } else {
        precedence(e) < 5
    };
    if paren {
        out.push('(');
    }
    let sp = if s.spaces { " " } else { "" };
    match e {
        Expr::Num(v) => write!(out, "{v:?}").unwrap(),
        Expr::T => out.push('t'),
        Expr::X(j) => {
            if m == 1 && !s.indexed {
                out.push('x');
            } else {
                write!(out, "x[{j}]").unwrap();
            }
        }
        Expr::Pi => out.push_str("pi"),
        Expr::Euler => out.push('e'),
        Expr::Def(j) => write!(out, "d{j}").unwrap(),
        Expr::Neg(a) | Expr::Plus(a) => {
            out.push(if matches!(e, Expr::Neg(_)) { '-' } else { '+' });
            print_at(a, 3, m, s, out);
        }
        Expr::Bin(op, a, b) => {
            let (l, r, sym) = match op {
                Op::Add => (1, 2, "+"),
                Op::Sub => (1, 2, "-"),
                Op::Mul => (2, 3, "*"),
                Op::Div => (2, 3, "/"),
                Op::Pow => (5, 3, if s.stars { "**" } else { "^" }),
            };
            print_at(a, l, m, s, out);
            write!(out, "{sp}{sym}{sp}").unwrap();
            print_at(b, r, m, s, out);
        }
        Expr::Call1(f, a) => {
            write!(out, "{}(", f1_name(*f)).unwrap();
            print_at(a, 0, m, s, out);
            out.push(')');
        }
        Expr::Call2(f, a, b) => {
            write!(out, "{}(", f2_name(*f)).unwrap();
            print_at(a, 0, m, s, out);
            write!(out, ",{sp}").unwrap();
            print_at(b, 0, m, s, out);
            out.push(')');
        }
    }
    if paren {
        out.push(')');
    }
}

// ---------------------------------------------------------------------------------------
// Strategies

fn literal() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 0.0..10.0f64,
        1 => prop::sample::select(vec![0.0, 1.0, 2.0, 0.5, 3.0, 1e300, 1e-300, 5e-324, 1e-7, 123456.789]),
        1 => any::<f64>().prop_filter_map("finite", |v| v.is_finite().then_some(v.abs())),
    ]
}

fn input() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -10.0..10.0f64,
        1 => prop::sample::select(vec![0.0, -0.0, 1.0, -1.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 1e308, -1e-310]),
    ]
}

fn tree(m: usize, defs: usize) -> BoxedStrategy<Expr> {
    let mut leaves: Vec<BoxedStrategy<Expr>> = vec![
        literal().prop_map(Expr::Num).boxed(),
        Just(Expr::T).boxed(),
        Just(Expr::Pi).boxed(),
        Just(Expr::Euler).boxed(),
        (0..m).prop_map(Expr::X).boxed(),
        (0..m).prop_map(Expr::X).boxed(),
    ];
    if defs > 0 {
        leaves.push((0..defs).prop_map(Expr::Def).boxed());
    }
    Union::new(leaves)
        .prop_recursive(6, 48, 2, |inner| {
            let op = prop::sample::select(vec![Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Pow]);
            let f1 = prop::sample::select(F1S.iter().map(|p| p.0).collect::<Vec<_>>());
            let f2 = prop::sample::select(F2S.iter().map(|p| p.0).collect::<Vec<_>>());
            prop_oneof![
                2 => inner.clone().prop_map(|a| Expr::Neg(Box::new(a))),
                1 => inner.clone().prop_map(|a| Expr::Plus(Box::new(a))),
                6 => (op, inner.clone(), inner.clone())
                    .prop_map(|(o, a, b)| Expr::Bin(o, Box::new(a), Box::new(b))),
                3 => (f1, inner.clone()).prop_map(|(f, a)| Expr::Call1(f, Box::new(a))),
                2 => (f2, inner.clone(), inner).prop_map(|(f, a, b)| Expr::Call2(f, Box::new(a), Box::new(b))),
            ]
        })
        .boxed()
}

/// References of definition `i` to definitions `>= i` become `t` (no cycles).
fn acyclic(e: Expr, i: usize) -> Expr {
    let b = |a: Box<Expr>| Box::new(acyclic(*a, i));
    match e {
        Expr::Def(j) if j >= i => Expr::T,
        Expr::Neg(a) => Expr::Neg(b(a)),
        Expr::Plus(a) => Expr::Plus(b(a)),
        Expr::Bin(o, l, r) => Expr::Bin(o, b(l), b(r)),
        Expr::Call1(f, a) => Expr::Call1(f, b(a)),
        Expr::Call2(f, l, r) => Expr::Call2(f, b(l), b(r)),
        other => other,
    }
}

#[derive(Debug, Clone)]
struct WellFormed {
    m: usize,
    defs: Vec<Expr>,
    /// Declare the definitions last to first (they may come in any order).
    reversed: bool,
    exprs: Vec<Expr>,
    style: Style,
    points: Vec<(f64, Vec<f64>)>,
}

fn well_formed() -> impl Strategy<Value = WellFormed> {
    (1usize..=3, 0usize..=3).prop_flat_map(|(m, ndefs)| {
        let style = (any::<bool>(), any::<bool>(), any::<bool>(), any::<bool>()).prop_map(
            |(minimal, spaces, stars, indexed)| Style {
                minimal,
                spaces,
                stars,
                indexed,
            },
        );
        (
            prop::collection::vec(tree(m, ndefs), ndefs),
            any::<bool>(),
            prop::collection::vec(tree(m, ndefs), 1..=3),
            style,
            prop::collection::vec((input(), prop::collection::vec(input(), m)), 1..=4),
        )
            .prop_map(move |(defs, reversed, exprs, style, points)| WellFormed {
                m,
                defs: defs
                    .into_iter()
                    .enumerate()
                    .map(|(i, d)| acyclic(d, i))
                    .collect(),
                reversed,
                exprs,
                style,
                points,
            })
    })
}

const TOKENS: &[&str] = &[
    "1",
    "2.5",
    ".5",
    "1e-4",
    "1E3",
    "1e",
    "1e+",
    "1e999",
    "0x10",
    "1..2",
    "007",
    "t",
    "x",
    "x[0]",
    "x[1]",
    "x[2]",
    "x[",
    "x[]",
    "x[-1]",
    "x[1.5]",
    "x[99999999999999999999999]",
    "[",
    "]",
    "pi",
    "e",
    "sin",
    "cos",
    "atan2",
    "min",
    "max",
    "pow",
    "sign",
    "cbrt",
    "log",
    "foo",
    "d0",
    "d1",
    "u0",
    "_",
    "(",
    "(",
    ")",
    ")",
    ",",
    "+",
    "-",
    "-",
    "*",
    "/",
    "^",
    "**",
    "***",
    "@",
    "#",
    "$",
    "!",
    "é",
    "∑",
    "😀",
    "\u{0}",
    " ",
    "\t",
    "\n",
    "",
    "sin(",
    "min(1",
    "min(1,2,3)",
    "sin()",
    "((((((((",
    "))))",
    "--------",
    "2^2^2^2",
    "1/0",
    "0/0",
];

fn soup() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::collection::vec(prop::sample::select(TOKENS), 0..24).prop_map(|t| t.concat()),
        2 => prop::collection::vec(prop::sample::select(TOKENS), 0..24).prop_map(|t| t.join(" ")),
        1 => any::<String>(),
        1 => "[a-z0-9+*/^().,\\[\\] -]{0,40}",
    ]
}

/// Deep nesting of one kind: parentheses, signs, powers or calls.
fn deep() -> impl Strategy<Value = String> {
    (0usize..4, 0usize..1200).prop_map(|(kind, n)| match kind {
        0 => format!("{}x{}", "(".repeat(n), ")".repeat(n)),
        1 => format!("{}x", "-".repeat(n)),
        2 => format!("x{}", "^x".repeat(n)),
        _ => format!("{}x{}", "sin(".repeat(n), ")".repeat(n)),
    })
}

// ---------------------------------------------------------------------------------------
// Properties

fn same(got: f64, want: f64) -> bool {
    got == want || (got.is_nan() && want.is_nan())
}

fn column_in_source(err: &ExprError, src: &str) -> bool {
    (1..=src.chars().count() + 1).contains(&err.column)
}

/// Evaluates `set`'s expression `id` at a few points, NaN and infinities included.
fn eval_everywhere(set: &ExprSet, id: etsmc_core::expr::ExprId, m: usize) {
    let mut slots = vec![0.0; set.time_slots()];
    for v in [
        0.0,
        -1.5,
        3.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e308,
    ] {
        set.prepare(v, &mut slots);
        let _ = set.eval(id, v, &vec![v; m], &slots);
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn token_soups_never_panic(m in 0usize..=3, src in prop_oneof![soup(), deep()]) {
        let mut set = ExprSet::new(m, &[]).unwrap();
        match set.add("f", &src) {
            Ok(id) => eval_everywhere(&set, id, m),
            Err(err) => {
                prop_assert_eq!(err.field.as_str(), "f");
                prop_assert!(column_in_source(&err, &src), "column {} for {:?}", err.column, src);
                prop_assert!(!err.message.is_empty());
            }
        }
    }

    #[test]
    fn soups_as_definitions_never_panic(
        m in 0usize..=3,
        defs in prop::collection::vec(
            (prop::sample::select(vec!["d0", "d1", "u0", "sin", "x", "1a", "", "a b", "é", "_"]), soup()),
            0..4,
        ),
        src in soup(),
    ) {
        let defs: Vec<(String, String)> = defs.into_iter().map(|(n, s)| (n.to_string(), s)).collect();
        match ExprSet::new(m, &defs) {
            Ok(mut set) => {
                if let Ok(id) = set.add("f", &src) {
                    eval_everywhere(&set, id, m);
                }
            }
            Err(err) => {
                prop_assert!(err.field.starts_with("definitions."), "{}", err.field);
                let name = &err.field["definitions.".len()..];
                let source = defs.iter().find(|(n, _)| n == name).map(|p| p.1.as_str());
                prop_assert!(source.is_some(), "{} names no definition", err.field);
                prop_assert!(column_in_source(&err, source.unwrap()), "column {} in {:?}", err.column, source);
            }
        }
    }

    #[test]
    fn doubling_definitions_stay_bounded(k in 1usize..80, m in 1usize..=2) {
        // d_i = d_(i-1) * t + d_(i-1): a DAG of size k, a tree of size 2^k.
        let x = if m == 1 { "x" } else { "x[1]" };
        let mut defs = vec![("d0".to_string(), format!("{x} + 1"))];
        for i in 1..k {
            defs.push((format!("d{i}"), format!("d{p} * t + d{p}", p = i - 1)));
        }
        let mut set = ExprSet::new(m, &defs).unwrap();
        match set.add("f", &format!("d{}", k - 1)) {
            Ok(id) => eval_everywhere(&set, id, m),
            Err(err) => prop_assert_eq!(err.column, 1),
        }
    }

    #[test]
    fn well_formed_expressions_evaluate_like_a_tree_walk(case in well_formed()) {
        let WellFormed { m, defs, reversed, exprs, style, points } = case;
        let mut named: Vec<(String, String)> = defs
            .iter()
            .enumerate()
            .map(|(i, d)| (format!("d{i}"), print(d, m, style)))
            .collect();
        if reversed {
            named.reverse();
        }
        let mut set = ExprSet::new(m, &named)
            .unwrap_or_else(|e| panic!("definitions {named:?} do not compile: {e}"));
        let mut ids = Vec::new();
        for (k, e) in exprs.iter().enumerate() {
            let src = print(e, m, style);
            let id = set
                .add(&format!("f{k}"), &src)
                .unwrap_or_else(|err| panic!("{src:?} does not compile: {err}"));
            ids.push((id, src));
        }
        // And with the slots shared (every slot loading the slots of its subtrees).
        let mut shared = set.clone();
        shared.share_time_slots().unwrap();
        let mut slots = vec![0.0; set.time_slots()];
        let mut shared_slots = vec![0.0; shared.time_slots()];
        for (t, x) in &points {
            set.prepare(*t, &mut slots);
            shared.prepare(*t, &mut shared_slots);
            let env = Env { t: *t, x, defs: &defs };
            for ((id, src), e) in ids.iter().zip(&exprs) {
                let got = set.eval(*id, *t, x, &slots);
                let want = eval(e, &env);
                prop_assert!(
                    same(got, want),
                    "{} at t = {}, x = {:?} (definitions {:?}): compiled {} ({:#x}), tree walk {} ({:#x})",
                    src, t, x, named, got, got.to_bits(), want, want.to_bits()
                );
                let got = shared.eval(*id, *t, x, &shared_slots);
                prop_assert!(
                    same(got, want),
                    "{} at t = {}, x = {:?}, slots shared: compiled {} ({:#x}), tree walk {} ({:#x})",
                    src, t, x, got, got.to_bits(), want, want.to_bits()
                );
                if let Some(c) = set.constant(*id) {
                    prop_assert!(same(c, want), "{}: constant {} but evaluates to {}", src, c, want);
                }
            }
        }
        // Packed: every expression at every point's state in one program (at the first
        // point's time), and the slots at all the points' times in another.
        let (t0, _) = &points[0];
        let outputs: Vec<(etsmc_core::expr::ExprId, u32)> = (0..points.len())
            .flat_map(|p| ids.iter().map(move |(id, _)| (*id, (p * m) as u32)))
            .collect();
        let packed = shared.pack(&outputs).expect("a few small expressions pack");
        let states: Vec<f64> = points.iter().flat_map(|(_, x)| x.iter().copied()).collect();
        shared.prepare(*t0, &mut shared_slots);
        let mut out = vec![0.0; outputs.len()];
        packed.run(*t0, &states, &shared_slots, &mut out);
        for (p, (_, x)) in points.iter().enumerate() {
            let env = Env { t: *t0, x, defs: &defs };
            for (k, ((_, src), e)) in ids.iter().zip(&exprs).enumerate() {
                let (got, want) = (out[p * ids.len() + k], eval(e, &env));
                prop_assert!(
                    same(got, want),
                    "{} at t = {}, x = {:?}, packed: {} ({:#x}), tree walk {} ({:#x})",
                    src, t0, x, got, got.to_bits(), want, want.to_bits()
                );
            }
        }
        let times: Vec<f64> = points.iter().map(|(t, _)| *t).collect();
        let packed = shared.pack_times(times.len()).expect("a few slots pack");
        let n = shared.time_slots();
        let mut all = vec![0.0; n * times.len()];
        packed.run(0.0, &times, &[], &mut all);
        for (a, &t) in times.iter().enumerate() {
            shared.prepare(t, &mut shared_slots);
            for k in 0..n {
                let (got, want) = (all[a * n + k], shared_slots[k]);
                prop_assert!(same(got, want), "slot {} at t = {}: packed {}, prepare {}", k, t, got, want);
            }
        }
    }
}
