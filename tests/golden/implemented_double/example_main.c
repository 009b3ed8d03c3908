/* Example: the knee controller on a simulated locked-output SEA
 * (jm th'' + bm th' = u - k th, spring torque k th; semi-implicit Euler with
 * 20 substeps per sample), then the PD gains it runs and an online retune that
 * reproduces them. */
#include <stdio.h>

#include "knee.h"
#include "knee_design.h"

static double knee_example_abs(double x)
{
    return x < 0.0 ? -x : x;
}

int main(void)
{
    const double jm = 0.9851, bm = 1.9702, k = 1534.0;
    const double h = KNEE_SAMPLE_TIME_S / 20.0;
    const double tau_desired = 22.5; /* N*m step */
    double th = 0.0, om = 0.0, kp = 0.0, kd = 0.0;
    knee_t ctl;
    int n, i, rc, same;
    knee_init(&ctl);
    for (n = 0; n <= (int)(0.05 * KNEE_RATE_HZ); ++n) {
        const double tau_k = k * th;
        const double u = knee_step(&ctl, (double)tau_desired, (double)tau_k);
        if (n % (int)(0.005 * KNEE_RATE_HZ + 1) == 0) {
            printf("t = %7.4f s  tau_k = %9.4f N*m  u = %9.4f N*m  dhat = %8.4f%s\n",
                   n * KNEE_SAMPLE_TIME_S, tau_k, u, (double)ctl.dhat,
                   ctl.saturated ? "  (saturated)" : "");
        }
        for (i = 0; i < 20; ++i) {
            om += h * (u - bm * om - k * th) / jm;
            th += h * om;
        }
    }
    /* The gains knee_step runs are the exported constants KNEE_KP, KNEE_KD.
     * They were tuned at 1000 Hz on the loop that runs (method
     * "implemented": the sampled plant with its delays and this controller) for
     * 30 Hz, zeta_d = 1. knee_tune() cannot do that: it
     * solves the corrected bandwidth equation (13) on the delay-free continuous
     * model, and called with that demand it returns the corrected delay-free gains,
     * which are NOT these and run faster than demanded on the sampled loop.
     * At the delay-free equivalent demand of the gains, the bandwidth and damping of
     * H_n with them (KNEE_MODEL_BANDWIDTH_HZ, KNEE_MODEL_DAMPING), knee_tune()
     * returns the exported gains, to rounding. Retuned online for a changed jm, bm or
     * k, it keeps that bandwidth and damping of H_n (it does not tune the sampled
     * loop; the filter coefficients in knee.c stay those of the export). */
    printf("exported gains (run by knee_step): K_P = %.17g, K_D = %.17g s\n",
           KNEE_KP, KNEE_KD);
    rc = knee_tune(jm, bm, k, 2.0 * 3.141592653589793 * KNEE_MODEL_BANDWIDTH_HZ,
                   KNEE_MODEL_DAMPING, &kp, &kd);
    printf("retune at their delay-free equivalent demand (%.10g Hz, damping %.10g): "
           "status %d, K_P = %.17g, K_D = %.17g s\n",
           KNEE_MODEL_BANDWIDTH_HZ, KNEE_MODEL_DAMPING, rc, kp, kd);
    same = rc == KNEE_TUNE_OK
           && knee_example_abs(kp - KNEE_KP) <= 1e-9 * knee_example_abs(KNEE_KP)
           && knee_example_abs(kd - KNEE_KD) <= 1e-9 * knee_example_abs(KNEE_KD) + 1e-12;
    printf("the retune %s the exported gains\n", same ? "reproduces" : "does NOT reproduce");
    return same ? 0 : 1;
}
