/* The firmware loop of main.c for one scalar type; main.c includes it once per type with
 * REAL (float or double), LIT(x) (a literal of that type), FN(name) (the library's
 * function of the variant), AGENT, CONFIG, OUTPUT, BROADCAST, BITS (an unsigned integer
 * as wide as REAL), BITS_FMT, TYPE_NAME and RUN (the name of the function defined here).
 *
 * The scenario is crates/etsmc-ffi/examples/firmware.rs's, line for line: a leader
 * x0' = 1 - x0/2 and two followers ticked every dt = 2^-10 s for 4096 ticks, integrated by
 * explicit Euler here, in the main loop, as firmware would read its sensors. */

static void FN(drift1)(void *user, REAL t, const REAL *x, REAL *f) {
    (void)user;
    (void)t;
    *f = -*x;
}

static void FN(drift2)(void *user, REAL t, const REAL *x, REAL *f) {
    (void)user;
    (void)t;
    *f = LIT(0.5) * *x - LIT(0.125) * *x * *x * *x;
}

static int RUN(void) {
    const REAL dt = LIT(1.0) / LIT(1024.0);
    const REAL disturbance = LIT(0.0625); /* on follower 1, unknown to its agent */
    static AGENT agents[2];               /* caller-allocated, static: no heap */
    char field[32] = "";
    const REAL weight21 = LIT(2.0);       /* follower 2 hears follower 1 */

    CONFIG c1 = {
        .k = LIT(2.0), .tau = LIT(0.5),
        .rule = ETSMC_RULE_STATIC, .rule_params = {LIT(1.0) / LIT(64.0)},
        .signal = ETSMC_SIGNAL_TRACKING, .mode = ETSMC_MODE_GAP,
        .min_interval = LIT(1.0) / LIT(128.0), .max_interval = (REAL)INFINITY,
        .pin = LIT(1.0), .alpha = LIT(0.0), .dt = dt,
        .weights = NULL, .n_weights = 0,
        .drift = FN(drift1), .user = NULL,
    };
    CONFIG c2 = {
        .k = LIT(1.5), .tau = LIT(0.75),
        .rule = ETSMC_RULE_SINHA2017,
        .rule_params = {LIT(0.75), LIT(1.0) / LIT(16.0), LIT(1.0) / LIT(1024.0), LIT(0.25), LIT(1.0)},
        .signal = ETSMC_SIGNAL_SIGMA, .mode = ETSMC_MODE_GAP,
        .min_interval = LIT(0.0), .max_interval = LIT(0.25),
        .pin = LIT(0.0), .alpha = LIT(0.5), .dt = dt,
        .weights = &weight21, .n_weights = 1,
        .drift = FN(drift2), .user = NULL,
    };
    if (!ok(FN(new)(&agents[0], sizeof agents[0], &c1, field, sizeof field), "new 1", field) ||
        !ok(FN(new)(&agents[1], sizeof agents[1], &c2, field, sizeof field), "new 2", field)) {
        return 1;
    }

    REAL x0 = LIT(0.0), x1 = LIT(2.0), x2 = LIT(-1.0);
    REAL u1 = LIT(0.0), u2 = LIT(0.0);
    /* Before the first update follower 2 knows follower 1's initial state (v = 0). */
    BROADCAST first = {.x = x1, .v = LIT(0.0)};
    if (!ok(FN(receive)(&agents[1], 0, &first), "receive", NULL)) {
        return 1;
    }
    for (uint64_t tick = 0; tick <= 4096; tick++) {
        if (tick > 0) { /* the plant over one tick, with the controls held */
            REAL v0 = LIT(1.0) - LIT(0.5) * x0;
            x0 += dt * v0;
            x1 += dt * (-x1 + u1 + disturbance);
            x2 += dt * ((LIT(0.5) * x2 - LIT(0.125) * x2 * x2 * x2) + u2);
        }
        OUTPUT o1, o2;
        EtsmcStatus (*sample)(AGENT *, uint64_t, REAL, REAL, OUTPUT *) = tick == 0 ? FN(init) : FN(step);
        if (!ok(FN(observe_leader)(&agents[0], x0, LIT(1.0) - LIT(0.5) * x0), "leader", NULL) ||
            !ok(sample(&agents[0], tick, x1, -x1 + u1 + disturbance, &o1), "step 1", NULL) ||
            !ok(sample(&agents[1], tick, x2, (LIT(0.5) * x2 - LIT(0.125) * x2 * x2 * x2) + u2, &o2),
                "step 2", NULL)) {
            return 1;
        }
        u1 = o1.u;
        u2 = o2.u;
        /* The radio: follower 1's broadcast reaches follower 2 for the next tick. */
        if (o1.fired && !ok(FN(receive)(&agents[1], 0, &o1.broadcast), "receive", NULL)) {
            return 1;
        }
        BITS b1, b2;
        memcpy(&b1, &u1, sizeof b1);
        memcpy(&b2, &u2, sizeof b2);
        printf("%s %" PRIu64 " " BITS_FMT " " BITS_FMT "\n", TYPE_NAME, tick, b1, b2);
    }
    return 0;
}
