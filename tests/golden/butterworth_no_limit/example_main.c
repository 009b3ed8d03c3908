/* Example: the hip controller on a simulated locked-output SEA
 * (jm th'' + bm th' = u - k th, spring torque k th; semi-implicit Euler with
 * 20 substeps per sample), then the PD gains it runs and an online retune that
 * reproduces them. */
#include <stdio.h>

#include "hip.h"
#include "hip_design.h"

static double hip_example_abs(double x)
{
    return x < 0.0 ? -x : x;
}

int main(void)
{
    const double jm = 0.9851, bm = 1.9702, k = 1534.0;
    const double h = HIP_SAMPLE_TIME_S / 20.0;
    const double tau_desired = 10.0; /* N*m step */
    double th = 0.0, om = 0.0, kp = 0.0, kd = 0.0;
    hip_t ctl;
    int n, i, rc, same;
    hip_init(&ctl);
    for (n = 0; n <= (int)(0.05 * HIP_RATE_HZ); ++n) {
        const double tau_k = k * th;
        const double u = hip_step(&ctl, (double)tau_desired, (double)tau_k);
        if (n % (int)(0.005 * HIP_RATE_HZ + 1) == 0) {
            printf("t = %7.4f s  tau_k = %9.4f N*m  u = %9.4f N*m  dhat = %8.4f%s\n",
                   n * HIP_SAMPLE_TIME_S, tau_k, u, (double)ctl.dhat,
                   ctl.saturated ? "  (saturated)" : "");
        }
        for (i = 0; i < 20; ++i) {
            om += h * (u - bm * om - k * th) / jm;
            th += h * om;
        }
    }
    /* The gains hip_step runs are the exported constants HIP_KP, HIP_KD.
     * How they were tuned is not recorded (they were given to discretize()).
     * At the delay-free equivalent demand of the gains, the bandwidth and damping of
     * H_n with them (HIP_MODEL_BANDWIDTH_HZ, HIP_MODEL_DAMPING), hip_tune()
     * returns the exported gains, to rounding. Retuned online for a changed jm, bm or
     * k, it keeps that bandwidth and damping of H_n (it does not tune the sampled
     * loop; the filter coefficients in hip.c stay those of the export). */
    printf("exported gains (run by hip_step): K_P = %.17g, K_D = %.17g s\n",
           HIP_KP, HIP_KD);
    rc = hip_tune(jm, bm, k, 2.0 * 3.141592653589793 * HIP_MODEL_BANDWIDTH_HZ,
                  HIP_MODEL_DAMPING, &kp, &kd);
    printf("retune at their delay-free equivalent demand (%.10g Hz, damping %.10g): "
           "status %d, K_P = %.17g, K_D = %.17g s\n",
           HIP_MODEL_BANDWIDTH_HZ, HIP_MODEL_DAMPING, rc, kp, kd);
    same = rc == HIP_TUNE_OK
           && hip_example_abs(kp - HIP_KP) <= 1e-9 * hip_example_abs(HIP_KP)
           && hip_example_abs(kd - HIP_KD) <= 1e-9 * hip_example_abs(HIP_KD) + 1e-12;
    printf("the retune %s the exported gains\n", same ? "reproduces" : "does NOT reproduce");
    return same ? 0 : 1;
}
