/* internal.h — helpers shared by the sensing sources (not for other stages). */
#ifndef SMALAB_SENSING_INTERNAL_H
#define SMALAB_SENSING_INTERNAL_H

#include <stddef.h>

struct cJSON;

/* A JSON array of `n` numbers printed with 17 significant digits, so that
 * strtod reads back the identical doubles (cJSON's own printer stops at 15
 * when those are within an epsilon). Non-finite values become null. */
struct cJSON *sensing_json_numbers(const double *v, size_t n);

#endif
