/* A tiny FMI 2 host for the example FMU (tests/test_native_toolchain.py): compiled for linux64 and for
   win64 with the same toolchain, it loads Oscillator.so / Oscillator.dll, runs Co-Simulation steps and
   a fixed-step Model Exchange integration, restores a serialized state, tries bad calls, and prints
   the results one line each ("key value ...", numbers as %.17g). The two platforms' outputs agree to
   rounding: the test compares them.

     host <library> <guid> */
#include "fmw_test_host.h"

enum { VR_X = 1, VR_V = 3, VR_ZETA = 6, VR_F = 7, VR_ENERGY = 8 };

int main(int argc, char **argv) {
    void *lib;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    const fmi2ValueReference out_vr[3] = {VR_X, VR_V, VR_ENERGY}, in_vr[2] = {VR_F, VR_ZETA}, zero = 0;
    const fmi2Real in[2] = {1.0, 0.1};
    fmi2Real y[3], x[2], dx[2], k[4][2], z, restored[3], h = 0.01, t = 0.0;
    fmi2Integer crossings;
    fmi2Boolean positive;
    fmi2Component c;
    fmi2FMUstate state = NULL, copy = NULL;
    fmi2EventInfo info;
    fmi2Byte *blob;
    size_t size;
    int i, j, bad = 0;

    if (argc != 3) { fprintf(stderr, "usage: host <library> <guid>\n"); return 1; }
    if (!(lib = open_library(argv[1]))) { fprintf(stderr, "cannot load %s\n", argv[1]); return 2; }
    {
        FmwHostApi api;
        if (fmw_host_load(lib, &api) != 0) return 2;

        /* Co-Simulation: 10 s in steps of 10 ms, a serialized state taken at 1 s and restored at 2 s */
        if (!(c = api.instantiate("cs", fmi2CoSimulation, argv[2], NULL, &callbacks, fmi2False, fmi2False))) return 3;
        CHECK(api.setup(c, fmi2False, 0.0, 0.0, fmi2True, 10.0));
        CHECK(api.set_real(c, in_vr, 2, in));
        CHECK(api.enter_init(c));
        CHECK(api.exit_init(c));
        for (i = 1; i <= 1000; i++) {
            CHECK(api.do_step(c, t, h, fmi2True));
            t = i * h;
            if (i == 100) {
                CHECK(api.get_state(c, &state));
                CHECK(api.state_size(c, state, &size));
                blob = (fmi2Byte *)malloc(size);
                CHECK(api.serialize(c, state, blob, size));
                CHECK(api.free_state(c, &state));
                CHECK(api.deserialize(c, blob, size, &copy));
                free(blob);
            }
            if (i == 200) {
                CHECK(api.get_real(c, out_vr, 3, y));
                CHECK(api.set_state(c, copy));
                CHECK(api.free_state(c, &copy));
                CHECK(api.get_real(c, out_vr, 3, restored));
                printf("cs-restored %.17g %.17g %.17g\n", restored[0], restored[1], restored[2]);
                for (j = 101; j <= 200; j++) CHECK(api.do_step(c, (j - 1) * h, h, fmi2True));
                CHECK(api.get_real(c, out_vr, 3, restored));
                printf("cs-replayed %d\n", memcmp(y, restored, sizeof y) == 0);
            }
            if (i % 100 == 0) {
                CHECK(api.get_real(c, out_vr, 3, y));
                CHECK(api.get_integer(c, &zero, 1, &crossings));
                CHECK(api.get_boolean(c, &zero, 1, &positive));
                printf("cs %.17g %.17g %.17g %.17g %d %d\n", t, y[0], y[1], y[2], (int)crossings, (int)positive);
            }
        }
        /* bad calls: each must return fmi2Error (no crash), the ones with an instance with a message */
        bad += api.get_real(NULL, out_vr, 1, y) == fmi2Error;
        bad += api.get_real(c, NULL, 1, y) == fmi2Error;
        bad += api.do_step(c, 3.0, h, fmi2True) == fmi2Error;             /* not the FMU's time */
        bad += api.deserialize(c, (const fmi2Byte *)"not a state", 11, &copy) == fmi2Error;
        bad += api.instantiate("x", fmi2CoSimulation, "{wrong}", NULL, &callbacks, fmi2False, fmi2False) == NULL;
        printf("bad-calls %d of 5 refused, %d errors logged\n", bad, errors_logged);
        CHECK(api.terminate(c));
        api.free_instance(c);

        /* Model Exchange: classical Runge-Kutta by the host through the derivatives, 1 ms steps */
        if (!(c = api.instantiate("me", fmi2ModelExchange, argv[2], NULL, &callbacks, fmi2False, fmi2False))) return 3;
        CHECK(api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(api.set_real(c, in_vr, 2, in));
        CHECK(api.enter_init(c));
        CHECK(api.exit_init(c));
        CHECK(api.new_discrete(c, &info));
        CHECK(api.enter_cont(c));
        CHECK(api.get_states(c, x, 2));
        h = 1e-3;
        for (i = 1; i <= 5000; i++) {
            double t0 = (i - 1) * h, xs[2];
            for (j = 0; j < 4; j++) {
                double a = j == 0 ? 0.0 : j == 3 ? 1.0 : 0.5;
                xs[0] = x[0] + (j ? a * h * k[j - 1][0] : 0.0);
                xs[1] = x[1] + (j ? a * h * k[j - 1][1] : 0.0);
                CHECK(api.set_time(c, t0 + a * h));
                CHECK(api.set_states(c, xs, 2));
                CHECK(api.derivatives(c, dx, 2));
                k[j][0] = dx[0];
                k[j][1] = dx[1];
            }
            x[0] += h / 6.0 * (k[0][0] + 2 * k[1][0] + 2 * k[2][0] + k[3][0]);
            x[1] += h / 6.0 * (k[0][1] + 2 * k[1][1] + 2 * k[2][1] + k[3][1]);
            CHECK(api.set_time(c, i * h));
            CHECK(api.set_states(c, x, 2));
            CHECK(api.indicators(c, &z, 1));
            CHECK(api.get_integer(c, &zero, 1, &crossings));
            if ((z > 0) != (crossings % 2 == 0)) {        /* the indicator changed sign: an event */
                CHECK(api.enter_event(c));
                CHECK(api.new_discrete(c, &info));
                CHECK(api.enter_cont(c));
            }
            if (i % 500 == 0) {
                CHECK(api.get_real(c, out_vr, 3, y));
                CHECK(api.get_integer(c, &zero, 1, &crossings));
                printf("me %.17g %.17g %.17g %.17g %d\n", i * h, y[0], y[1], y[2], (int)crossings);
            }
        }
        CHECK(api.terminate(c));
        api.free_instance(c);
    }
    return 0;
}
