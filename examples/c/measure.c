/* The cost of one step of an f32 agent with m = 1 and 4 neighbours (etsmc_f32_n4), for
 * the README's table:
 *
 *   measure RULE TICKS        runs TICKS steps and prints the events; under
 *     valgrind --tool=callgrind --toggle-collect=etsmc_f32_n4_step
 *   the instructions counted are those of the steps alone (drift callback included);
 *   measure stack RULE TICKS  the deepest stack any of the steps used (host, x86-64),
 *     by painting the stack below the caller's frame before each step.
 *
 * RULE: sinha2017 (the paper's, on the gap of sigma, heartbeat 0.5 s), static (0.01 on the
 * gap of sigma) or periodic (every 10 ticks). A pinned follower of a leader x0 = sin-free
 * ramp, four neighbours whose broadcasts arrive every 10 ticks, plant x' = -x + u. */

#include <inttypes.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "etsmc.h"

#define PROBE 16384
#define PAINT 0xA5

/* Stack painting reads a local array another call left behind: deliberate. */
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

/* Fills PROBE bytes of stack below the caller's frame with PAINT; returns where. */
__attribute__((noinline)) static uintptr_t paint(void) {
    volatile unsigned char pad[PROBE];
    for (size_t i = 0; i < PROBE; i++) {
        pad[i] = PAINT;
    }
    return (uintptr_t)pad;
}

/* Bytes at the top of the same region (at `where`, else SIZE_MAX) no longer PAINT. */
__attribute__((noinline)) static size_t painted_used(uintptr_t where) {
    volatile unsigned char pad[PROBE];
    if ((uintptr_t)pad != where) {
        return SIZE_MAX;
    }
    size_t i = 0;
    while (i < PROBE && pad[i] == PAINT) {
        i++;
    }
    return PROBE - i;
}

static void drift(void *user, float t, const float *x, float *f) {
    (void)user;
    (void)t;
    *f = -*x;
}

int main(int argc, char **argv) {
    int stack = argc > 1 && strcmp(argv[1], "stack") == 0;
    const char *rule = argc > 1 + stack ? argv[1 + stack] : "sinha2017";
    uint64_t ticks = argc > 2 + stack ? strtoull(argv[2 + stack], NULL, 10) : 100000;
    const float weights[4] = {0.25f, 0.25f, 0.25f, 0.25f};
    EtsmcConfigF32 c = {
        .k = 2.0f, .tau = 0.5f,
        .signal = ETSMC_SIGNAL_SIGMA, .mode = ETSMC_MODE_GAP,
        .min_interval = 0.0f, .max_interval = INFINITY,
        .pin = 1.0f, .alpha = 0.0f, .dt = 1e-3f,
        .weights = weights, .n_weights = 4, .drift = drift, .user = NULL,
    };
    if (strcmp(rule, "sinha2017") == 0) {
        c.rule = ETSMC_RULE_SINHA2017;
        float p[5] = {0.8f, 0.05f, 1e-3f, 0.2f, 1.0f};
        memcpy(c.rule_params, p, sizeof p);
        c.max_interval = 0.5f;
    } else if (strcmp(rule, "static") == 0) {
        c.rule = ETSMC_RULE_STATIC;
        c.rule_params[0] = 0.01f;
    } else if (strcmp(rule, "periodic") == 0) {
        c.rule = ETSMC_RULE_PERIODIC;
        c.rule_params[0] = 0.01f;
        c.mode = ETSMC_MODE_LEVEL;
    } else {
        fprintf(stderr, "unknown rule %s\n", rule);
        return 2;
    }
    static EtsmcAgentF32N4 agent;
    char field[32] = "";
    EtsmcStatus st = etsmc_f32_n4_new(&agent, sizeof agent, &c, field, sizeof field);
    if (st != ETSMC_STATUS_OK) {
        fprintf(stderr, "new: %s %s\n", etsmc_status_message(st), field);
        return 1;
    }
    float x = 3.0f, u = 0.0f, x0 = 0.0f;
    const float dt = 1e-3f;
    uint64_t events = 0;
    size_t deepest = 0;
    EtsmcOutputF32 out;
    for (uint64_t tick = 0; tick <= ticks; tick++) {
        if (tick > 0) {
            x += dt * (-x + u);
            x0 += dt * 0.5f;
        }
        if (tick % 10 == 0) {
            for (size_t k = 0; k < 4; k++) {
                EtsmcBroadcastF32 b = {.x = x0 + 0.1f * (float)k, .v = 0.5f};
                st = etsmc_f32_n4_receive(&agent, k, &b);
                if (st != ETSMC_STATUS_OK) {
                    return 1;
                }
            }
        }
        etsmc_f32_n4_observe_leader(&agent, x0, 0.5f);
        uintptr_t where = stack ? paint() : 0;
        st = tick == 0 ? etsmc_f32_n4_init(&agent, tick, x, -x + u, &out)
                       : etsmc_f32_n4_step(&agent, tick, x, -x + u, &out);
        if (stack) {
            size_t used = painted_used(where);
            if (used == SIZE_MAX) {
                fprintf(stderr, "the probe moved: no measurement\n");
                return 1;
            }
            deepest = used > deepest ? used : deepest;
        }
        if (st != ETSMC_STATUS_OK) {
            fprintf(stderr, "step: %s\n", etsmc_status_message(st));
            return 1;
        }
        u = out.u;
        events += out.fired;
    }
    printf("%s: %" PRIu64 " steps, %" PRIu64 " events (%.4f per step), final x = %.4f\n", rule,
           ticks, events, (double)events / (double)(ticks + 1), (double)x);
    if (stack) {
        printf("deepest stack of a step: %zu bytes\n", deepest);
    }
    return 0;
}
