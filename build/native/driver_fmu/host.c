/* A small FMI 2 host for Driver.fmu (tests/test_native_driver.py): compiled for linux64 and win64 with the same
   toolchain, it loads Driver.so / Driver.dll and prints one line per result ("key value ...", numbers as %.17g),
   so that the two platforms' outputs can be compared:

   - Co-Simulation in a closed loop with a toy unicycle (mass, wheel radius and resistance: the FMU's
     controller.* parameters; yaw rate from the torque difference), every output at every 20th step;
   - a serialized state taken at step 100, restored at step 200 and replayed (bit-identical: "replayed 1");
   - a bad input (NaN) refused with fmi2Error and the run going on; Model Exchange refused at fmi2Instantiate.

     host <library> <guid> <steps> <step size>

   Value references: gnt_driver.variables' order (build/native/driver_fmu/driver_fmu_data.h): inputs v0 w0 x0 y0
   psi0 = 0..4, outputs tau_cmd_r tau_cmd_l v_ref distance = 5..8, cycle_done = 9, controller.wheel_radius_m,
   mass_kg, resistance_N = 10, 11, 12. */
#include <math.h>

#include "fmw_test_host.h"

typedef struct {
    double v, w, x, y, psi;
} toy;

static void print_values(const char *key, double t, const double *v, size_t n, int done) {
    size_t i;
    printf("%s %.17g", key, t);
    for (i = 0; i < n; i++) printf(" %.17g", v[i]);
    printf(" %d\n", done);
}

/* one explicit Euler step of the toy vehicle under the torques tau[0] (right), tau[1] (left) */
static void toy_step(toy *s, const double tau[2], const double p[3], double h) {
    const double force = (tau[0] + tau[1]) / p[0] - (s->v > 0.0 ? p[2] : 0.0);
    s->v = s->v + h * force / p[1];
    if (s->v < 0.0) s->v = 0.0;
    s->w += h * 0.25 * (tau[0] - tau[1]);
    s->psi += h * s->w;
    s->x += h * s->v * cos(s->psi);
    s->y += h * s->v * sin(s->psi);
}

int main(int argc, char **argv) {
    void *lib;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    const fmi2ValueReference in_vr[5] = {0, 1, 2, 3, 4}, out_vr[4] = {5, 6, 7, 8}, done_vr = 9,
                             par_vr[3] = {10, 11, 12};
    fmi2Real y[4], replay[4], u[5], p[3], nan_value = NAN, h;
    fmi2Boolean done;
    fmi2Component c;
    fmi2FMUstate state = NULL, copy = NULL;
    fmi2Byte *blob;
    size_t size;
    toy s = {0, 0, 0, 0, 0}, saved_toy = {0, 0, 0, 0, 0};
    int step, steps, refused;

    if (argc != 5) { fprintf(stderr, "usage: host <library> <guid> <steps> <step size>\n"); return 1; }
    steps = atoi(argv[3]);
    h = atof(argv[4]);
    if (!(lib = open_library(argv[1]))) { fprintf(stderr, "cannot load %s\n", argv[1]); return 2; }
    {
        FmwHostApi api;
        if (fmw_host_load(lib, &api) != 0) return 2;

        printf("me-refused %d\n", api.instantiate("me", fmi2ModelExchange, argv[2], NULL, &callbacks, fmi2False,
                                              fmi2False) == NULL);
        errors_logged = 0;
        if (!(c = api.instantiate("cs", fmi2CoSimulation, argv[2], NULL, &callbacks, fmi2False, fmi2False))) return 3;
        CHECK(api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(api.enter_init(c));
        CHECK(api.exit_init(c));
        CHECK(api.get_real(c, par_vr, 3, p));
        for (step = 0; step < steps; step++) {
            const double t = step * h;
            u[0] = s.v; u[1] = s.w; u[2] = s.x; u[3] = s.y; u[4] = s.psi;
            CHECK(api.set_real(c, in_vr, 5, u));
            CHECK(api.do_step(c, t, h, fmi2True));
            CHECK(api.get_real(c, out_vr, 4, y));
            toy_step(&s, y, p, h);
            if (step + 1 == 100) {
                saved_toy = s;
                CHECK(api.get_state(c, &state));
                CHECK(api.state_size(c, state, &size));
                blob = (fmi2Byte *)malloc(size);
                CHECK(api.serialize(c, state, blob, size));
                CHECK(api.free_state(c, &state));
                CHECK(api.deserialize(c, blob, size, &copy));
                free(blob);
            }
            if (step + 1 == 200) {
                toy live = s;
                int j;
                CHECK(api.set_state(c, copy));
                CHECK(api.free_state(c, &copy));
                s = saved_toy;
                for (j = 100; j < 200; j++) {
                    u[0] = s.v; u[1] = s.w; u[2] = s.x; u[3] = s.y; u[4] = s.psi;
                    CHECK(api.set_real(c, in_vr, 5, u));
                    CHECK(api.do_step(c, j * h, h, fmi2True));
                    CHECK(api.get_real(c, out_vr, 4, replay));
                    toy_step(&s, replay, p, h);
                }
                printf("replayed %d\n", memcmp(y, replay, sizeof y) == 0 && memcmp(&s, &live, sizeof s) == 0);
            }
            if ((step + 1) % 20 == 0) {
                CHECK(api.get_boolean(c, &done_vr, 1, &done));
                print_values("cs", (step + 1) * h, y, 4, done);
            }
        }
        CHECK(api.set_real(c, in_vr, 1, &nan_value));
        refused = api.do_step(c, steps * h, h, fmi2True) == fmi2Error;
        u[0] = s.v;
        CHECK(api.set_real(c, in_vr, 1, u));
        CHECK(api.do_step(c, steps * h, h, fmi2True));
        CHECK(api.get_real(c, out_vr, 4, y));
        print_values("after-refusal", (steps + 1) * h, y, 4, 0);
        printf("bad-input refused %d, errors logged %d\n", refused, errors_logged);
        CHECK(api.terminate(c));
        api.free_instance(c);
    }
    return 0;
}
