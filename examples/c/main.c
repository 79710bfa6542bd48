/* A firmware-style main loop on the etsmc C library: a toy plant, a leader and two
 * agents exchanging broadcasts, in f32 and in f64. Prints, per tick, the bits of both
 * controls in hex, which .ci/run compares with the Rust agent's run of the same scenario
 * (crates/etsmc-ffi/examples/firmware.rs).
 *
 *   cargo build --release --manifest-path crates/etsmc-ffi/Cargo.toml
 *   cc -std=c11 -O2 -Wall -Wextra -Werror -I crates/etsmc-ffi/include examples/c/main.c \
 *      crates/etsmc-ffi/target/release/libetsmc_ffi.a -o firmware && ./firmware */

#include <inttypes.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "etsmc.h"

/* 1 when the call succeeded; otherwise says what failed (and which field) and gives 0. */
static int ok(EtsmcStatus status, const char *what, const char *field) {
    if (status == ETSMC_STATUS_OK) {
        return 1;
    }
    fprintf(stderr, "%s: %s%s%s\n", what, etsmc_status_message(status),
            field && *field ? ": " : "", field ? field : "");
    return 0;
}

/* The library's function of the variant in use. */
#define PASTE(a, b) a##b

#define REAL float
#define LIT(x) PASTE(x, f)
#define FN(name) PASTE(etsmc_f32_n4_, name)
#define AGENT EtsmcAgentF32N4
#define CONFIG EtsmcConfigF32
#define OUTPUT EtsmcOutputF32
#define BROADCAST EtsmcBroadcastF32
#define BITS uint32_t
#define BITS_FMT "%08" PRIx32
#define TYPE_NAME "f32"
#define RUN run_f32
#include "scenario.h"
#undef REAL
#undef LIT
#undef FN
#undef AGENT
#undef CONFIG
#undef OUTPUT
#undef BROADCAST
#undef BITS
#undef BITS_FMT
#undef TYPE_NAME
#undef RUN

#define REAL double
#define LIT(x) x
#define FN(name) PASTE(etsmc_f64_n8_, name)
#define AGENT EtsmcAgentF64N8
#define CONFIG EtsmcConfigF64
#define OUTPUT EtsmcOutputF64
#define BROADCAST EtsmcBroadcastF64
#define BITS uint64_t
#define BITS_FMT "%016" PRIx64
#define TYPE_NAME "f64"
#define RUN run_f64
#include "scenario.h"

int main(void) {
    return run_f32() || run_f64();
}
