//! Handing the free pages of the C heap back to the system once a large scenario is
//! built (README, "Large swarms"; benchmarks/README.md, the memory peak). Reading a scenario of 10^5..10^6 followers frees
//! its temporaries (the tree, the description, the edge list; a generator's arrays
//! before it) in the middle of glibc's heap, where they stay part of the process's
//! resident memory; the run's buffers then come on top of them. `malloc_trim` gives
//! those pages back (on a 10^6-follower swarm about 100 MB of a 500 MB peak). Elsewhere
//! than glibc there is nothing to do.

/// Scenarios with fewer followers are too small for their heap to matter.
const TRIM_MIN_FOLLOWERS: usize = 1 << 16;

/// Gives the heap's free pages back after building a scenario of `n` followers.
pub fn release_after_build(n: usize) {
    if n >= TRIM_MIN_FOLLOWERS {
        trim();
    }
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn trim() {
    unsafe extern "C" {
        fn malloc_trim(pad: usize) -> i32;
    }
    // SAFETY: glibc's `malloc_trim` takes no pointer and touches only free memory
    // (it returns whether it released any, which is of no use here).
    unsafe {
        malloc_trim(0);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn trim() {}
