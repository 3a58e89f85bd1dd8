/* The C examples' reference reader: Z.csv with a header line and rows
 * t,z1,..,zM, into the static array `reference` (at most MAX_SAMPLES rows).
 * Include after defining M and MAX_SAMPLES. */
#ifndef FLEXDAE_EXAMPLE_REFERENCE_CSV_H
#define FLEXDAE_EXAMPLE_REFERENCE_CSV_H

#include <stdio.h>

static double reference[MAX_SAMPLES][M];

/* The number of rows read, or -1 if the file cannot be opened or has no header. */
static int read_reference(const char *path) {
    FILE *file = fopen(path, "r");
    if (!file) {
        perror(path);
        return -1;
    }
    char header[256];
    if (!fgets(header, sizeof header, file)) {
        fclose(file);
        return -1;
    }
    int samples = 0;
    double t;
    for (; samples < MAX_SAMPLES; samples++) {
        if (fscanf(file, "%lf", &t) != 1) {
            break;
        }
        int read = 0;
        for (int j = 0; j < M; j++) {
            read += fscanf(file, ",%lf", &reference[samples][j]);
        }
        if (read != M) {
            break;
        }
    }
    fclose(file);
    return samples;
}

#endif
