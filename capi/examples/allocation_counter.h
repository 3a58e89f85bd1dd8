/* The C examples' hooks into the allocation counter of count_allocations.c.
 * Weak: without the counter linked in, an example runs and reports nothing. */
#ifndef FLEXDAE_EXAMPLE_ALLOCATION_COUNTER_H
#define FLEXDAE_EXAMPLE_ALLOCATION_COUNTER_H

#include <stdio.h>

long flexdae_example_allocations(void) __attribute__((weak));
void flexdae_example_count_allocations(int on) __attribute__((weak));

/* Count allocations from zero on. */
static void count_allocations_from_here(void) {
    if (flexdae_example_count_allocations) {
        flexdae_example_count_allocations(1);
    }
}

/* Say on stderr how many allocations `what` made since counting started;
 * with `again`, count from zero on, else stop. */
static void report_allocations(const char *what, int again) {
    if (flexdae_example_count_allocations) {
        flexdae_example_count_allocations(0);
        fprintf(stderr, "allocations during %s: %ld\n", what, flexdae_example_allocations());
        if (again) {
            flexdae_example_count_allocations(1);
        }
    }
}

#endif
