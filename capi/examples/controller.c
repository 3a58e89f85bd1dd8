/* A controller loop in C on the flexdae C library of the paper's robot
 * (make c-lib ROBOT=planar5dof): read the reference Z.csv (header t,z1,z2,
 * one row per sample), create the feedforward at rest at its first row, step
 * once per sample, and print each sample's time and torques (17 digits: they
 * read back exactly).
 *
 *   controller Z.csv H ORDER > u.csv
 *
 * With the allocation counter of count_allocations.c linked in, it also says
 * on stderr how many allocations the steps made.
 */
#include <stdio.h>
#include <stdlib.h>
#include "flexdae_planar5dof.h"

enum { N = FLEXDAE_PLANAR5DOF_N, M = FLEXDAE_PLANAR5DOF_M, MAX_SAMPLES = 100000 };

#include "allocation_counter.h"
#include "reference_csv.h"

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: %s Z.csv H ORDER\n", argv[0]);
        return 2;
    }
    int samples = read_reference(argv[1]);
    if (samples < 2) {
        fprintf(stderr, "%s: needs two samples or more\n", argv[1]);
        return 2;
    }
    double h = atof(argv[2]);
    size_t order = (size_t)atoi(argv[3]);
    /* the actuated axes near 0 and 0.3 rad, the elastic one at 0: the rest state's branch */
    double guess[N] = {0.0, 0.3, 0.0};
    FlexdaePlanar5dof *feedforward = NULL;
    count_allocations_from_here();
    FlexdaeStatus status = flexdae_planar5dof_create(NULL, h, order, guess, reference[0], &feedforward);
    if (status != FLEXDAE_OK) {
        fprintf(stderr, "create: status %d\n", (int)status);
        return 1;
    }
    report_allocations("create", 1);
    double u[M], q_m[M], v_m[M];
    for (int k = 1; k < samples; k++) {
        status = flexdae_planar5dof_step(feedforward, reference[k], u, q_m, v_m);
        if (status != FLEXDAE_OK) {
            char why[256];
            flexdae_planar5dof_last_error(feedforward, why, sizeof why);
            fprintf(stderr, "step %d: status %d: %s\n", k, (int)status, why);
            flexdae_planar5dof_destroy(feedforward);
            return 1;
        }
        printf("%.17g,%.17g,%.17g\n", k * h, u[0], u[1]);
    }
    char steps_made[32];
    snprintf(steps_made, sizeof steps_made, "%d steps", samples - 1);
    report_allocations(steps_made, 0);
    flexdae_planar5dof_destroy(feedforward);
    return 0;
}
