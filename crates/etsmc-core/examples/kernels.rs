//! The cost of the elementary functions on this CPU: etsmc's (SLEEF's 1-ULP kernels,
//! `etsmc_core::expr::math`) over whole blocks and one value at a time, against the C
//! library's (Rust's `f64::sin` and the others), as latency (a chain of dependent calls)
//! and throughput (eight independent chains, or a block of 4096 values). These numbers
//! bound what any program of the benchmarks' workloads can reach with the same functions
//! (benchmarks/README.md, "What the kernels alone cost").
//!
//! `cargo run --release -p etsmc-core --features sim --example kernels`
use std::hint::black_box;
use std::time::Instant;

use etsmc_core::expr::math;

/// Calls per measurement.
const CALLS: usize = 2_000_000;
/// Values of a block.
const BLOCK: usize = 4096;

/// One function three ways: etsmc's single value, etsmc's block, the C library's.
struct Function {
    name: &'static str,
    one: fn(f64) -> f64,
    each: fn(&mut [f64]),
    libm: fn(f64) -> f64,
}

fn pow2(x: f64) -> f64 {
    math::pow(x, 2.5)
}

fn pow2_each(lanes: &mut [f64]) {
    let b = [2.5; BLOCK];
    math::pow_each(lanes, &b[..lanes.len()]);
}

fn libm_pow2(x: f64) -> f64 {
    x.powf(2.5)
}

/// Nanoseconds per call of a chain of `CALLS` dependent calls (each argument the previous
/// value, kept in [0.5, 1]).
fn latency(f: fn(f64) -> f64) -> f64 {
    let mut v = black_box(0.3);
    let start = Instant::now();
    for _ in 0..CALLS {
        v = f(v) * 0.25 + 0.5;
    }
    black_box(v);
    start.elapsed().as_secs_f64() / CALLS as f64 * 1e9
}

/// Nanoseconds per value of eight independent chains.
fn throughput(f: fn(f64) -> f64) -> f64 {
    let mut w = black_box([0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65]);
    let start = Instant::now();
    for _ in 0..CALLS / 8 {
        for v in &mut w {
            *v = f(*v) * 0.25 + 0.5;
        }
    }
    black_box(w);
    start.elapsed().as_secs_f64() / CALLS as f64 * 1e9
}

/// Nanoseconds per value of a block call over `BLOCK` values (each call on a fresh copy of
/// the same arguments, whose copy is counted too).
fn block(f: fn(&mut [f64])) -> f64 {
    let source: Vec<f64> = (0..BLOCK)
        .map(|k| 0.5 + k as f64 / BLOCK as f64 * 0.5)
        .collect();
    let mut lanes = source.clone();
    let calls = CALLS / BLOCK;
    let start = Instant::now();
    for _ in 0..calls {
        lanes.copy_from_slice(&source);
        f(black_box(&mut lanes));
    }
    black_box(&lanes);
    start.elapsed().as_secs_f64() / (calls * BLOCK) as f64 * 1e9
}

/// The best of `n` measurements.
fn best(n: usize, mut measure: impl FnMut() -> f64) -> f64 {
    (0..n).map(|_| measure()).fold(f64::INFINITY, f64::min)
}

fn main() {
    let functions = [
        Function {
            name: "sin",
            one: math::sin,
            each: math::sin_each,
            libm: f64::sin,
        },
        Function {
            name: "cos",
            one: math::cos,
            each: math::cos_each,
            libm: f64::cos,
        },
        Function {
            name: "exp",
            one: math::exp,
            each: math::exp_each,
            libm: f64::exp,
        },
        Function {
            name: "cbrt",
            one: math::cbrt,
            each: math::cbrt_each,
            libm: f64::cbrt,
        },
        Function {
            name: "pow",
            one: pow2,
            each: pow2_each,
            libm: libm_pow2,
        },
    ];
    println!("SIMD level: {}", math::simd_level());
    println!(
        "ns per value | etsmc block | etsmc one: latency, throughput | C library: latency, throughput"
    );
    for f in &functions {
        let (one, each, libm) = (f.one, f.each, f.libm);
        println!(
            "{:5} | {:6.2} | {:6.2} {:6.2} | {:6.2} {:6.2}",
            f.name,
            best(5, || block(each)),
            best(5, || latency(one)),
            best(5, || throughput(one)),
            best(5, || latency(libm)),
            best(5, || throughput(libm)),
        );
    }
}
