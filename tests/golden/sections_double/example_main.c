/* Example: the ankle controller on a simulated locked-output SEA
 * (jm th'' + bm th' = u - k th, spring torque k th; semi-implicit Euler with
 * 20 substeps per sample), then the PD gains it runs and an online retune that
 * reproduces them. */
#include <stdio.h>

#include "ankle.h"
#include "ankle_design.h"

static double ankle_example_abs(double x)
{
    return x < 0.0 ? -x : x;
}

int main(void)
{
    const double jm = 0.9851, bm = 1.9702, k = 1534.0;
    const double h = ANKLE_SAMPLE_TIME_S / 20.0;
    const double tau_desired = 22.5; /* N*m step */
    double th = 0.0, om = 0.0, kp = 0.0, kd = 0.0;
    ankle_t ctl;
    int n, i, rc, same;
    ankle_init(&ctl);
    for (n = 0; n <= (int)(0.05 * ANKLE_RATE_HZ); ++n) {
        const double tau_k = k * th;
        const double u = ankle_step(&ctl, (double)tau_desired, (double)tau_k);
        if (n % (int)(0.005 * ANKLE_RATE_HZ + 1) == 0) {
            printf("t = %7.4f s  tau_k = %9.4f N*m  u = %9.4f N*m  dhat = %8.4f%s\n",
                   n * ANKLE_SAMPLE_TIME_S, tau_k, u, (double)ctl.dhat,
                   ctl.saturated ? "  (saturated)" : "");
        }
        for (i = 0; i < 20; ++i) {
            om += h * (u - bm * om - k * th) / jm;
            th += h * om;
        }
    }
    /* The gains ankle_step runs are the exported constants ANKLE_KP, ANKLE_KD.
     * How they were tuned is not recorded (they were given to discretize()).
     * At the delay-free equivalent demand of the gains, the bandwidth and damping of
     * H_n with them (ANKLE_MODEL_BANDWIDTH_HZ, ANKLE_MODEL_DAMPING), ankle_tune()
     * returns the exported gains, to rounding. Retuned online for a changed jm, bm or
     * k, it keeps that bandwidth and damping of H_n (it does not tune the sampled
     * loop; the filter coefficients in ankle.c stay those of the export). */
    printf("exported gains (run by ankle_step): K_P = %.17g, K_D = %.17g s\n",
           ANKLE_KP, ANKLE_KD);
    rc = ankle_tune(jm, bm, k, 2.0 * 3.141592653589793 * ANKLE_MODEL_BANDWIDTH_HZ,
                    ANKLE_MODEL_DAMPING, &kp, &kd);
    printf("retune at their delay-free equivalent demand (%.10g Hz, damping %.10g): "
           "status %d, K_P = %.17g, K_D = %.17g s\n",
           ANKLE_MODEL_BANDWIDTH_HZ, ANKLE_MODEL_DAMPING, rc, kp, kd);
    same = rc == ANKLE_TUNE_OK
           && ankle_example_abs(kp - ANKLE_KP) <= 1e-9 * ankle_example_abs(ANKLE_KP)
           && ankle_example_abs(kd - ANKLE_KD) <= 1e-9 * ankle_example_abs(ANKLE_KD) + 1e-12;
    printf("the retune %s the exported gains\n", same ? "reproduces" : "does NOT reproduce");
    return same ? 0 : 1;
}
