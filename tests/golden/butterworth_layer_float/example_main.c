/* Example: the knee controller on a simulated locked-output SEA
 * (jm th'' + bm th' = u - k th, spring torque k th; semi-implicit Euler with
 * 20 substeps per sample), then an online retune of the PD gains. */
#include <stdio.h>

#include "knee.h"
#include "knee_design.h"

int main(void)
{
    const double jm = 0.9851, bm = 1.9702, k = 1534.0;
    const double h = KNEE_SAMPLE_TIME_S / 20.0;
    const double tau_desired = 22.5; /* N*m step */
    double th = 0.0, om = 0.0, kp = 0.0, kd = 0.0;
    knee_t ctl;
    int n, i, rc;
    knee_init(&ctl);
    for (n = 0; n <= (int)(0.05 * KNEE_RATE_HZ); ++n) {
        const double tau_k = k * th;
        const double u = knee_step(&ctl, (float)tau_desired, (float)tau_k);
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
    rc = knee_tune(jm, bm, k, 2.0 * 3.141592653589793 * 30.000701514719715, 1.0, &kp, &kd);
    printf("retune at the design bandwidth, damping 1: status %d, K_P = %.10g, K_D = %.10g s\n",
           rc, kp, kd);
    return rc == KNEE_TUNE_OK ? 0 : 1;
}
