/* The preview solver in a C controller loop, on the flexdae C library of the
 * paper's robot (make c-lib ROBOT=planar5dof): read the reference Z.csv
 * (header t,z1,z2, one row per sample), create the preview solver at rest at
 * its first row with P samples of look-ahead (a negative P: chosen from the
 * robot's unstable internal dynamics), and step once per sample with the
 * newest row of the path, as a path planner's look-ahead buffer hands it
 * over. Each step returns the torque of the sample P steps back: the
 * controller runs the path with a fixed delay of P samples. Prints each
 * solved sample's time on the path and its torques (17 digits).
 *
 *   preview_controller Z.csv H ORDER P > u.csv
 *
 * For a robot that is not minimum phase this is the controller's only
 * feedforward (the causal create function refuses it); the paper's robot is
 * minimum phase and needs no preview, but the calls are the same.
 */
#include <stdio.h>
#include <stdlib.h>
#include "flexdae_planar5dof.h"

enum { N = FLEXDAE_PLANAR5DOF_N, M = FLEXDAE_PLANAR5DOF_M, MAX_SAMPLES = 100000 };

#include "allocation_counter.h"
#include "reference_csv.h"

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s Z.csv H ORDER P\n", argv[0]);
        return 2;
    }
    int samples = read_reference(argv[1]);
    if (samples < 2) {
        fprintf(stderr, "%s: needs two samples or more\n", argv[1]);
        return 2;
    }
    double h = atof(argv[2]);
    size_t order = (size_t)atoi(argv[3]);
    int64_t asked = atoll(argv[4]);
    double guess[N] = {0.0, 0.3, 0.0};
    FlexdaePlanar5dofPreview *solver = NULL;
    count_allocations_from_here();
    FlexdaeStatus status = flexdae_planar5dof_preview_create(NULL, h, order, asked, guess, reference[0], &solver);
    if (status != FLEXDAE_OK) {
        fprintf(stderr, "preview create: status %d\n", (int)status);
        return 1;
    }
    size_t preview = 0;
    flexdae_planar5dof_preview_samples(solver, &preview);
    report_allocations("create", 1);
    int steps = samples - 1 + (int)preview;
    double u[M];
    for (int k = 1; k <= steps; k++) {
        /* the newest row of the path (held at its end) goes in; the sample P back comes out */
        const double *newest = reference[k < samples ? k : samples - 1];
        status = flexdae_planar5dof_preview_step(solver, newest, u, NULL, NULL);
        if (status != FLEXDAE_OK) {
            char why[256];
            flexdae_planar5dof_preview_last_error(solver, why, sizeof why);
            fprintf(stderr, "step %d: status %d: %s\n", k, (int)status, why);
            flexdae_planar5dof_preview_destroy(solver);
            return 1;
        }
        printf("%.17g,%.17g,%.17g\n", (k - (int)preview) * h, u[0], u[1]);
    }
    char steps_made[32];
    snprintf(steps_made, sizeof steps_made, "%d steps", steps);
    report_allocations(steps_made, 0);
    flexdae_planar5dof_preview_destroy(solver);
    return 0;
}
