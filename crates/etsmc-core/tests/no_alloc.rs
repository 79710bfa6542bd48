//! `Agent::step` (with `receive` and `observe_leader`) never touches the heap.
//!
//! A counting global allocator wraps `System`. Its counters are thread-local, so the
//! test harness's other threads (output capture, other tests) do not disturb a count.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

use etsmc_core::{
    Agent, AgentParams, Broadcast, ReachingLaw, Real, SignalKind, SignalMode, TriggerParams,
};

struct Counting;

thread_local! {
    // `const` init and a `Cell<usize>` (no destructor): reading it never allocates and
    // never registers a TLS destructor, so it is safe to touch from inside the allocator.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn note_allocation() {
    // `try_with` so that allocations during thread teardown do not panic.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

// SAFETY: every method forwards to `System` with the caller's arguments unchanged;
// the bookkeeping touches only a thread-local `Cell` and never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarded contract of `GlobalAlloc::alloc`.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarded contract of `GlobalAlloc::alloc_zeroed`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarded contract of `GlobalAlloc::realloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded contract of `GlobalAlloc::dealloc`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by this thread while running `f`.
fn allocations_in<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCATIONS.with(Cell::get);
    let r = f();
    let after = ALLOCATIONS.with(Cell::get);
    (after - before, r)
}

const STEPS: usize = 10_000;
const N: usize = 8;

/// A follower with `n_nbrs` in-neighbours of weight 0.5 each, pinned with b = 1.
fn agent<T: Real, const M: usize>(trigger: TriggerParams<T>, n_nbrs: usize) -> Agent<T, M, N> {
    let weights = [T::lit(0.5); N];
    let params = AgentParams::new(
        ReachingLaw::new(T::lit(2.0), T::lit(0.5)).unwrap(),
        trigger,
        T::one(),
        [T::lit(0.25); M],
        T::lit(1e-3),
    )
    .unwrap();
    Agent::new(params, &weights[..n_nbrs]).unwrap()
}

/// `STEPS` ticks of receive + observe_leader + step with an Euler state update, entirely
/// on the stack. Returns a checksum of the outputs and the number of events.
fn run<T: Real, const M: usize>(agent: &mut Agent<T, M, N>, n_nbrs: usize) -> (T, usize) {
    let dt = T::lit(1e-3);
    let drift = |t: T, x: &[T], out: &mut [T]| {
        for (o, &xi) in out.iter_mut().zip(x) {
            *o = T::lit(0.1) * xi.sin() + t.cos();
        }
    };
    let mut x = [T::lit(3.0); M];
    for (j, xj) in x.iter_mut().enumerate() {
        *xj += T::lit(j as f64);
    }
    let mut f = [T::zero(); M];
    drift(T::zero(), &x, &mut f);
    agent
        .observe_leader([T::zero(); M], [T::zero(); M])
        .unwrap();
    let mut u = agent.init(0, &x, &f, &drift).unwrap().u;
    let mut checksum = T::zero();
    let mut events = 0;
    for k in 1..=STEPS {
        let t = T::lit(k as f64) * dt;
        // Neighbours and leader follow a slow sinusoid.
        let xn = [T::lit(0.5) * t.sin(); M];
        let vn = [T::lit(0.5) * t.cos(); M];
        for slot in 0..n_nbrs {
            agent.receive(slot, &Broadcast { x: xn, v: vn }).unwrap();
        }
        agent.observe_leader(xn, vn).unwrap();
        // Explicit Euler with the held control, then the true right-hand side.
        drift(t, &x, &mut f);
        for j in 0..M {
            x[j] += dt * (f[j] + u[j]);
        }
        drift(t, &x, &mut f);
        let mut xdot = [T::zero(); M];
        for j in 0..M {
            xdot[j] = f[j] + u[j];
        }
        let out = agent.step(k as u64, &x, &xdot, &drift).unwrap();
        u = out.u;
        checksum += out.sigma[0] + out.decision.g;
        events += usize::from(out.broadcast.is_some());
    }
    (black_box(checksum), events)
}

#[test]
fn agent_steps_do_not_allocate() {
    let sinha64 = TriggerParams::<f64>::sinha2017(0.8, 0.8, 1e-4, 0.2499, 1.0).unwrap();
    let dyn64 = TriggerParams::<f64>::dynamic(0.5, 2.0, 1.0, 0.1)
        .unwrap()
        .with_signal(SignalKind::Sigma, SignalMode::Gap)
        .unwrap()
        .with_min_interval(2e-3)
        .unwrap()
        .with_max_interval(0.05)
        .unwrap();
    let sinha32 = TriggerParams::<f32>::sinha2017(0.8, 0.8, 1e-4, 0.2499, 1.0)
        .unwrap()
        .with_signal(SignalKind::Tracking, SignalMode::Gap)
        .unwrap();
    let dyn32 = TriggerParams::<f32>::dynamic(0.5, 2.0, 1.0, 0.0).unwrap();

    // Built outside the counted region.
    let mut a = agent::<f64, 1>(sinha64, 3);
    let mut b = agent::<f64, 2>(dyn64, 5);
    let mut c = agent::<f32, 1>(sinha32, 2);
    let mut d = agent::<f32, 2>(dyn32, 8);

    let (count, results) = allocations_in(|| {
        let ra = run(&mut a, 3);
        let rb = run(&mut b, 5);
        let rc = run(&mut c, 2);
        let rd = run(&mut d, 8);
        (ra, rb, rc, rd)
    });
    assert_eq!(count, 0, "4 x {STEPS} agent steps allocated {count} times");

    // The runs did real work: finite outputs and some events, not one per step for the
    // dynamic trigger with its dwell time.
    let (ra, rb, rc, rd) = results;
    assert!(ra.0.is_finite() && rb.0.is_finite() && rc.0.is_finite() && rd.0.is_finite());
    assert!(ra.1 > 0 && rb.1 > 0 && rc.1 > 0 && rd.1 > 0, "{results:?}");
    assert!(
        rb.1 < STEPS,
        "dwell 2e-3 at dt 1e-3 allows at most every other step"
    );
}

#[test]
fn the_counter_sees_allocations() {
    let (count, ()) = allocations_in(|| {
        black_box(Box::new(black_box(7u64)));
        black_box(Vec::<u8>::with_capacity(black_box(1)));
    });
    assert!(
        count >= 2,
        "counted {count} allocations for a Box and a Vec"
    );
}
