/* One communication step of the powertrain: C counterpart of powertrain/model.py PowertrainModel.step (and
 * _note_limits) on the solvers of build/native/solvers/.
 *
 *   - The allocation (plan) is decided at the step's start from the inputs and the battery state (SOC, v1,
 *     v2) and held over the step, as the Python's; so the right-hand side changes at every step and the
 *     integration restarts at every communication point (with the last step size as its first guess). The
 *     solver's whole state between steps is then (t, x, h): an FMU state needs no solver internals.
 *   - The solver: DOP853 (scipy's step control) with t_bound at the step's end. The armature currents are the
 *     stiff-ish part: their eigenvalue is about -(1/tau_current + Ra/La) (-2250 /s for husky_24V, -700 /s
 *     for hauler_48V_LFP), within DOP853's stability at the steps its accuracy asks at rtol 1e-8 (a 10 ms
 *     step takes ~50 evaluations), and an explicit method meets the kinks of the allocation (duty limit,
 *     bridge off) without a Jacobian that jumps. A drive with a much shorter current time constant (La or
 *     tau_current micro-seconds: eigenvalues of -1e6 /s and beyond) makes DOP853 crawl at its stability
 *     limit: after PT_STIFF_SWITCH_RHS evaluations on a step Rodas5P (L-stable, Jacobian by differences)
 *     redoes the step from its start, as the vehicle's stepper does (LSODA in the Python switches alike).
 *   - A step needing more than PT_MAX_RHS_PER_STEP evaluations is refused with the state unchanged. */
#include <math.h>
#include <string.h>

#include "powertrain_fmu.h"

static int rhs(void *user, double t, const double *y, double *dydt)
{
    const PtFmu *f = (const PtFmu *)user;
    (void)t;
    pt_drive_rhs_held(&f->drive, y, f->run.omega, &f->run.plan, &f->held, dydt);
    return 0;
}

static long rhs_count(const PtFmu *f, int kind)
{
    gnt_ode_info info;
    if (kind == PT_SOLVER_DOP853)
        gnt_dop853_info(f->dop, &info);
    else
        gnt_rodas5p_info(f->rod, &info);
    return info.n_rhs;
}

static const char *message(const PtFmu *f, int kind)
{
    return kind == PT_SOLVER_DOP853 ? gnt_dop853_message(f->dop) : gnt_rodas5p_message(f->rod);
}

/* Integrate with `kind` from (run.t, run.x) to t_end into x_new; a GNT_ODE_* code (the message in the solver). */
static int integrate(PtFmu *f, int kind, double t_end, long budget, gnt_ode_info *info)
{
    gnt_ode_options o = gnt_ode_default_options();
    int rc;
    o.rtol = f->rtol;
    o.atol = f->atol;
    o.first_step = f->run.h_hint;
    o.t_bound = t_end;              /* the plan holds over this step only, as solve_ivp's t_span */
    o.max_rhs = budget;
    o.autonomous = 1;               /* inputs and plan held: f does not depend on t */
    if (kind == PT_SOLVER_DOP853) {
        rc = gnt_dop853_init(f->dop, rhs, NULL, f, &o, f->run.t, f->run.x);
        if (rc == GNT_ODE_OK)
            rc = gnt_dop853_advance(f->dop, t_end, f->x_new);
        gnt_dop853_info(f->dop, info);
    } else {
        rc = gnt_rodas5p_init(f->rod, rhs, NULL, NULL, f, &o, f->run.t, f->run.x);
        if (rc == GNT_ODE_OK)
            rc = gnt_rodas5p_advance(f->rod, t_end, f->x_new);
        gnt_rodas5p_info(f->rod, info);
    }
    f->run.n_rhs += rhs_count(f, kind);
    return rc;
}

/* The step's integration: the solver of PT_SOLVER, DOP853 handing a stiff step to Rodas5P. */
static int advance(FmwInstance *fi, PtFmu *f, double t_end, int *kind, gnt_ode_info *info)
{
    int rc;
    *kind = PT_SOLVER == 2 ? PT_SOLVER_RODAS5P : PT_SOLVER_DOP853;
    rc = integrate(f, *kind, t_end, PT_SOLVER == 0 ? PT_STIFF_SWITCH_RHS : PT_MAX_RHS_PER_STEP, info);
    if (rc == GNT_ODE_ERR_TOO_MUCH_WORK && PT_SOLVER == 0) {
        fmw_log(fi, fmi2OK, "at t = %.9g s: DOP853 spent %ld right-hand-side evaluations on the step (stiff); "
                "Rodas5P takes it over", f->run.t, PT_STIFF_SWITCH_RHS);
        f->run.n_handovers++;
        *kind = PT_SOLVER_RODAS5P;
        f->run.h_hint = 0.0;        /* DOP853's step is its stability limit, not Rodas5P's */
        rc = integrate(f, *kind, t_end, PT_MAX_RHS_PER_STEP, info);
    }
    return rc;
}

int pt_note_limits(FmwInstance *fi, PtRun *run, double t)
{
    unsigned active = 0;
    int s, cause, noted = 0;
    for (s = 0; s < 2; s++)
        if (run->plan.cause[s] != PT_NONE)
            active |= 1u << run->plan.cause[s];
    for (cause = 1; cause <= PT_MAX_CAUSE; cause++)          /* sorted(active - self._active) */
        if ((active >> cause & 1u) && !(run->active >> cause & 1u)) {
            fmw_log(fi, fmi2Warning, "t = %.6g s: %s", t, pt_cause_text(cause));
            noted = 1;
        }
    run->active = active;
    return noted;
}

fmi2Status pt_step(FmwInstance *fi, PtFmu *f, double h)
{
    PtRun *run = &f->run;
    const double omega[2] = {f->u_valid[0], f->u_valid[1]}, tau_cmd[2] = {f->u_valid[2], f->u_valid[3]};
    const double t_start = run->t;
    gnt_ode_info info;
    int kind, rc, noted, c;
    pt_drive_plan(&f->drive, omega, tau_cmd, run->x[4], run->x[2], run->x[3], &run->plan);
    run->omega[0] = omega[0];
    run->omega[1] = omega[1];
    pt_drive_hold(&f->drive, run->omega, &run->plan, &f->held);
    noted = pt_note_limits(fi, run, t_start);
    rc = advance(fi, f, t_start + h, &kind, &info);
    if (rc != GNT_ODE_OK) {
        if (rc == GNT_ODE_ERR_TOO_MUCH_WORK) {
            fmw_log(fi, fmi2Error, "at t = %.9g s: the integration from t = %.6g s to %.6g s needed more than %ld "
                    "right-hand-side evaluations (stopped at t = %.6g s); the step is not taken (try shorter "
                    "communication steps)", t_start, t_start, t_start + h, PT_MAX_RHS_PER_STEP, info.t_step);
            f->run = f->before;
            fmw_refuse(fi);
        } else {
            fmw_log(fi, fmi2Error, "at t = %.9g s: powertrain integration failed at t = %.6g s: %s", t_start,
                    info.t_step, message(f, kind));
        }
        return fmi2Error;
    }
    memcpy(run->x, f->x_new, sizeof run->x);
    if (info.h_last > 0.0)
        run->h_hint = info.h_next > 0.0 ? info.h_next : info.h_last;
    run->solver = kind;
    for (c = 0; c < PT_N_REGEN; c++)
        run->e_lost[c] += pt_plan_lost(&run->plan, c + 1) * h;
    run->t += h;
    return noted ? fmi2Warning : fmi2OK;
}
