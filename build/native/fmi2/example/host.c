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
        LOAD(fmi2InstantiateTYPE, instantiate, "fmi2Instantiate");
        LOAD(fmi2FreeInstanceTYPE, free_instance, "fmi2FreeInstance");
        LOAD(fmi2SetupExperimentTYPE, setup, "fmi2SetupExperiment");
        LOAD(fmi2EnterInitializationModeTYPE, enter_init, "fmi2EnterInitializationMode");
        LOAD(fmi2ExitInitializationModeTYPE, exit_init, "fmi2ExitInitializationMode");
        LOAD(fmi2SetRealTYPE, set_real, "fmi2SetReal");
        LOAD(fmi2GetRealTYPE, get_real, "fmi2GetReal");
        LOAD(fmi2GetIntegerTYPE, get_integer, "fmi2GetInteger");
        LOAD(fmi2GetBooleanTYPE, get_boolean, "fmi2GetBoolean");
        LOAD(fmi2DoStepTYPE, do_step, "fmi2DoStep");
        LOAD(fmi2TerminateTYPE, terminate, "fmi2Terminate");
        LOAD(fmi2GetFMUstateTYPE, get_state, "fmi2GetFMUstate");
        LOAD(fmi2SetFMUstateTYPE, set_state, "fmi2SetFMUstate");
        LOAD(fmi2FreeFMUstateTYPE, free_state, "fmi2FreeFMUstate");
        LOAD(fmi2SerializedFMUstateSizeTYPE, state_size, "fmi2SerializedFMUstateSize");
        LOAD(fmi2SerializeFMUstateTYPE, serialize, "fmi2SerializeFMUstate");
        LOAD(fmi2DeSerializeFMUstateTYPE, deserialize, "fmi2DeSerializeFMUstate");
        LOAD(fmi2EnterEventModeTYPE, enter_event, "fmi2EnterEventMode");
        LOAD(fmi2NewDiscreteStatesTYPE, new_discrete, "fmi2NewDiscreteStates");
        LOAD(fmi2EnterContinuousTimeModeTYPE, enter_cont, "fmi2EnterContinuousTimeMode");
        LOAD(fmi2SetTimeTYPE, set_time, "fmi2SetTime");
        LOAD(fmi2SetContinuousStatesTYPE, set_states, "fmi2SetContinuousStates");
        LOAD(fmi2GetContinuousStatesTYPE, get_states, "fmi2GetContinuousStates");
        LOAD(fmi2GetDerivativesTYPE, derivatives, "fmi2GetDerivatives");
        LOAD(fmi2GetEventIndicatorsTYPE, indicators, "fmi2GetEventIndicators");

        /* Co-Simulation: 10 s in steps of 10 ms, a serialized state taken at 1 s and restored at 2 s */
        if (!(c = instantiate("cs", fmi2CoSimulation, argv[2], NULL, &callbacks, fmi2False, fmi2False))) return 3;
        CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2True, 10.0));
        CHECK(set_real(c, in_vr, 2, in));
        CHECK(enter_init(c));
        CHECK(exit_init(c));
        for (i = 1; i <= 1000; i++) {
            CHECK(do_step(c, t, h, fmi2True));
            t = i * h;
            if (i == 100) {
                CHECK(get_state(c, &state));
                CHECK(state_size(c, state, &size));
                blob = (fmi2Byte *)malloc(size);
                CHECK(serialize(c, state, blob, size));
                CHECK(free_state(c, &state));
                CHECK(deserialize(c, blob, size, &copy));
                free(blob);
            }
            if (i == 200) {
                CHECK(get_real(c, out_vr, 3, y));
                CHECK(set_state(c, copy));
                CHECK(free_state(c, &copy));
                CHECK(get_real(c, out_vr, 3, restored));
                printf("cs-restored %.17g %.17g %.17g\n", restored[0], restored[1], restored[2]);
                for (j = 101; j <= 200; j++) CHECK(do_step(c, (j - 1) * h, h, fmi2True));
                CHECK(get_real(c, out_vr, 3, restored));
                printf("cs-replayed %d\n", memcmp(y, restored, sizeof y) == 0);
            }
            if (i % 100 == 0) {
                CHECK(get_real(c, out_vr, 3, y));
                CHECK(get_integer(c, &zero, 1, &crossings));
                CHECK(get_boolean(c, &zero, 1, &positive));
                printf("cs %.17g %.17g %.17g %.17g %d %d\n", t, y[0], y[1], y[2], (int)crossings, (int)positive);
            }
        }
        /* bad calls: each must return fmi2Error (no crash), the ones with an instance with a message */
        bad += get_real(NULL, out_vr, 1, y) == fmi2Error;
        bad += get_real(c, NULL, 1, y) == fmi2Error;
        bad += do_step(c, 3.0, h, fmi2True) == fmi2Error;             /* not the FMU's time */
        bad += deserialize(c, (const fmi2Byte *)"not a state", 11, &copy) == fmi2Error;
        bad += instantiate("x", fmi2CoSimulation, "{wrong}", NULL, &callbacks, fmi2False, fmi2False) == NULL;
        printf("bad-calls %d of 5 refused, %d errors logged\n", bad, errors_logged);
        CHECK(terminate(c));
        free_instance(c);

        /* Model Exchange: classical Runge-Kutta by the host through the derivatives, 1 ms steps */
        if (!(c = instantiate("me", fmi2ModelExchange, argv[2], NULL, &callbacks, fmi2False, fmi2False))) return 3;
        CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(set_real(c, in_vr, 2, in));
        CHECK(enter_init(c));
        CHECK(exit_init(c));
        CHECK(new_discrete(c, &info));
        CHECK(enter_cont(c));
        CHECK(get_states(c, x, 2));
        h = 1e-3;
        for (i = 1; i <= 5000; i++) {
            double t0 = (i - 1) * h, xs[2];
            for (j = 0; j < 4; j++) {
                double a = j == 0 ? 0.0 : j == 3 ? 1.0 : 0.5;
                xs[0] = x[0] + (j ? a * h * k[j - 1][0] : 0.0);
                xs[1] = x[1] + (j ? a * h * k[j - 1][1] : 0.0);
                CHECK(set_time(c, t0 + a * h));
                CHECK(set_states(c, xs, 2));
                CHECK(derivatives(c, dx, 2));
                k[j][0] = dx[0];
                k[j][1] = dx[1];
            }
            x[0] += h / 6.0 * (k[0][0] + 2 * k[1][0] + 2 * k[2][0] + k[3][0]);
            x[1] += h / 6.0 * (k[0][1] + 2 * k[1][1] + 2 * k[2][1] + k[3][1]);
            CHECK(set_time(c, i * h));
            CHECK(set_states(c, x, 2));
            CHECK(indicators(c, &z, 1));
            CHECK(get_integer(c, &zero, 1, &crossings));
            if ((z > 0) != (crossings % 2 == 0)) {        /* the indicator changed sign: an event */
                CHECK(enter_event(c));
                CHECK(new_discrete(c, &info));
                CHECK(enter_cont(c));
            }
            if (i % 500 == 0) {
                CHECK(get_real(c, out_vr, 3, y));
                CHECK(get_integer(c, &zero, 1, &crossings));
                printf("me %.17g %.17g %.17g %.17g %d\n", i * h, y[0], y[1], y[2], (int)crossings);
            }
        }
        CHECK(terminate(c));
        free_instance(c);
    }
    return 0;
}
