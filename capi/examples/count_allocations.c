/* An allocation counter for the examples: link with
 *   -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=posix_memalign,--wrap=aligned_alloc
 * and every allocation of the program and of the static flexdae library
 * passes here; while counting is on, each is counted. */
#include <stddef.h>
#include <stdlib.h>

void *__real_malloc(size_t size);
void *__real_calloc(size_t count, size_t size);
void *__real_realloc(void *pointer, size_t size);
int __real_posix_memalign(void **pointer, size_t alignment, size_t size);
void *__real_aligned_alloc(size_t alignment, size_t size);

static int counting;
static long allocations;

void flexdae_example_count_allocations(int on) {
    if (on) {
        allocations = 0;
    }
    counting = on;
}

long flexdae_example_allocations(void) { return allocations; }

void *__wrap_malloc(size_t size) {
    allocations += counting;
    return __real_malloc(size);
}

void *__wrap_calloc(size_t count, size_t size) {
    allocations += counting;
    return __real_calloc(count, size);
}

void *__wrap_realloc(void *pointer, size_t size) {
    allocations += counting;
    return __real_realloc(pointer, size);
}

int __wrap_posix_memalign(void **pointer, size_t alignment, size_t size) {
    allocations += counting;
    return __real_posix_memalign(pointer, alignment, size);
}

void *__wrap_aligned_alloc(size_t alignment, size_t size) {
    allocations += counting;
    return __real_aligned_alloc(alignment, size);
}
