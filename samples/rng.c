/* rng.c — the one random generator of samples/: splitmix64, chosen for
 * being tiny, fast and identical on every platform. */
#include "samples_internal.h"

#include <math.h>

void samples_rng_seed(samples_rng *r, uint64_t seed) { r->state = seed ^ 0x5a17ab5eed5ULL; }

uint64_t samples_rng_next(samples_rng *r)
{
    uint64_t z = (r->state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

double samples_rng_uniform(samples_rng *r) { return (double)(samples_rng_next(r) >> 11) * 0x1.0p-53; }

double samples_rng_range(samples_rng *r, double lo, double hi)
{
    return lo + (hi - lo) * samples_rng_uniform(r);
}

double samples_rng_gauss(samples_rng *r)
{
    double u1 = samples_rng_uniform(r), u2 = samples_rng_uniform(r);
    return sqrt(-2.0 * log(1.0 - u1)) * cos(2.0 * M_PI * u2);
}
