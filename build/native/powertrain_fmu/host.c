/* A small FMI 2 host for Powertrain.fmu (tests/test_native_powertrain.py): compiled for linux64 and win64 with
   the same toolchain, it loads Powertrain.so / Powertrain.dll and prints one line per result ("key value ...",
   numbers as %.17g), so that the two platforms' outputs can be compared:

   - Co-Simulation, 300 steps of 10 ms with wheel speeds and torque requests that change at every step (driving,
     then braking), every Real output at every 50th;
   - a serialized state taken at step 100, restored at step 200 and replayed (bit-identical: "replayed 1");
   - a bad input (NaN) refused with fmi2Error, and the run going on;
   - Model Exchange: the derivatives at the initial state and after 1 s of classical Runge-Kutta (1 ms).

     host <library> <guid> <first output value reference> <number of Real outputs> <number of states> */
#include <math.h>

#define MAX_OUT 64
#define MAX_STATES 64

#include "fmw_test_host.h"

static void print_values(const char *key, double t, const double *v, size_t n) {
    size_t i;
    printf("%s %.17g", key, t);
    for (i = 0; i < n; i++) printf(" %.17g", v[i]);
    printf("\n");
}

/* omega_r0, omega_l0 [rad/s], tau_cmd_r, tau_cmd_l [N m]: accelerate, then brake */
static void profile(double t, double u[4]) {
    const double w = t < 1.5 ? 3.0 * t : 4.5 - 2.0 * (t - 1.5);
    u[0] = w;
    u[1] = 0.9 * w;
    u[2] = t < 1.5 ? 25.0 + 5.0 * sin(7.0 * t) : -40.0;
    u[3] = t < 1.5 ? 20.0 : -35.0;
}

int main(int argc, char **argv) {
    void *lib;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference out_vr[MAX_OUT], in_vr[4] = {0, 1, 2, 3};
    fmi2Real y[MAX_OUT], replay[MAX_OUT], u[4], x[MAX_STATES], dx[MAX_STATES], k[4][MAX_STATES], xs[MAX_STATES];
    fmi2Real h = 0.01, nan_value = NAN;
    fmi2Component c;
    fmi2FMUstate state = NULL, copy = NULL;
    fmi2EventInfo info;
    fmi2Byte *blob;
    fmi2Status s;
    size_t size, n_out, nx, i;
    int step, j, refused;

    if (argc != 6) { fprintf(stderr, "usage: host <library> <guid> <first output vr> <outputs> <states>\n"); return 1; }
    n_out = (size_t)atoi(argv[4]);
    nx = (size_t)atoi(argv[5]);
    if (n_out > MAX_OUT || nx > MAX_STATES) return 1;
    for (i = 0; i < n_out; i++) out_vr[i] = (fmi2ValueReference)(atoi(argv[3]) + (int)i);
    if (!(lib = open_library(argv[1]))) { fprintf(stderr, "cannot load %s\n", argv[1]); return 2; }
    {
        FmwHostApi api;
        if (fmw_host_load(lib, &api) != 0) return 2;

        /* Co-Simulation (a limit starting to act is fmi2Warning: accepted) */
        if (!(c = api.instantiate("cs", fmi2CoSimulation, argv[2], NULL, &callbacks, fmi2False, fmi2False))) return 3;
        CHECK(api.setup(c, fmi2True, 1e-8, 0.0, fmi2False, 0.0));
        CHECK(api.enter_init(c));
        CHECK(api.exit_init(c));
        for (step = 0; step < 300; step++) {
            double t = step * h;
            profile(t, u);
            CHECK(api.set_real(c, in_vr, 4, u));
            s = api.do_step(c, t, h, fmi2True);
            if (s > fmi2Warning) { fprintf(stderr, "doStep at %g -> %d\n", t, (int)s); return 3; }
            if (step + 1 == 100) {
                CHECK(api.get_state(c, &state));
                CHECK(api.state_size(c, state, &size));
                blob = (fmi2Byte *)malloc(size);
                CHECK(api.serialize(c, state, blob, size));
                CHECK(api.free_state(c, &state));
                CHECK(api.deserialize(c, blob, size, &copy));
                free(blob);
            }
            if (step + 1 == 200) {
                CHECK(api.get_real(c, out_vr, n_out, y));
                CHECK(api.set_state(c, copy));
                CHECK(api.free_state(c, &copy));
                for (j = 100; j < 200; j++) {
                    profile(j * h, u);
                    CHECK(api.set_real(c, in_vr, 4, u));
                    if (api.do_step(c, j * h, h, fmi2True) > fmi2Warning) return 3;
                }
                CHECK(api.get_real(c, out_vr, n_out, replay));
                printf("replayed %d\n", memcmp(y, replay, n_out * sizeof(double)) == 0);
            }
            if ((step + 1) % 50 == 0) {
                CHECK(api.get_real(c, out_vr, n_out, y));
                print_values("cs", (step + 1) * h, y, n_out);
            }
        }
        CHECK(api.set_real(c, in_vr, 1, &nan_value));
        refused = api.do_step(c, 3.0, h, fmi2True) == fmi2Error;
        profile(3.0, u);
        CHECK(api.set_real(c, in_vr, 4, u));
        if (api.do_step(c, 3.0, h, fmi2True) > fmi2Warning) return 3;
        printf("bad-input refused %d, errors logged %d\n", refused, errors_logged);
        CHECK(api.terminate(c));
        api.free_instance(c);

        /* Model Exchange: classical Runge-Kutta by the host, 1 ms steps, constant inputs */
        if (!(c = api.instantiate("me", fmi2ModelExchange, argv[2], NULL, &callbacks, fmi2False, fmi2False))) return 3;
        CHECK(api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        profile(0.5, u);
        CHECK(api.set_real(c, in_vr, 4, u));
        CHECK(api.enter_init(c));
        CHECK(api.exit_init(c));
        CHECK(api.new_discrete(c, &info));
        CHECK(api.enter_cont(c));
        CHECK(api.get_states(c, x, nx));
        if (api.derivatives(c, dx, nx) > fmi2Warning) return 3;
        print_values("me-der0", 0.0, dx, nx);
        h = 1e-3;
        for (step = 0; step < 1000; step++) {
            double t0 = step * h;
            for (j = 0; j < 4; j++) {
                double a = j == 0 ? 0.0 : j == 3 ? 1.0 : 0.5;
                for (i = 0; i < nx; i++) xs[i] = x[i] + (j ? a * h * k[j - 1][i] : 0.0);
                CHECK(api.set_time(c, t0 + a * h));
                CHECK(api.set_states(c, xs, nx));
                if (api.derivatives(c, k[j], nx) > fmi2Warning) return 3;
            }
            for (i = 0; i < nx; i++) x[i] += h / 6.0 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
        }
        CHECK(api.set_time(c, 1.0));
        CHECK(api.set_states(c, x, nx));
        CHECK(api.get_real(c, out_vr, n_out, y));
        print_values("me", 1.0, y, n_out);
        CHECK(api.terminate(c));
        api.free_instance(c);
    }
    return 0;
}
