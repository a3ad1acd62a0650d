#include "core.h"

#include <math.h>
#include <stdlib.h>

core_series *core_series_create(size_t n)
{
    core_series *s = calloc(1, sizeof *s);
    if (!s)
        return NULL;
    s->n = n;
    s->time_s = calloc(n ? n : 1, sizeof *s->time_s);
    s->value = calloc(n ? n : 1, sizeof *s->value);
    if (!s->time_s || !s->value) {
        core_series_destroy(s);
        return NULL;
    }
    return s;
}

void core_series_destroy(core_series *s)
{
    if (!s)
        return;
    free(s->time_s);
    free(s->value);
    free(s);
}

double core_series_interp(const core_series *s, double t_s)
{
    if (!s || s->n == 0)
        return NAN;
    if (t_s <= s->time_s[0])
        return s->value[0];
    if (t_s >= s->time_s[s->n - 1])
        return s->value[s->n - 1];
    size_t lo = 0, hi = s->n - 1; /* time_s[lo] <= t < time_s[hi] */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (s->time_s[mid] <= t_s)
            lo = mid;
        else
            hi = mid;
    }
    double w = (t_s - s->time_s[lo]) / (s->time_s[hi] - s->time_s[lo]);
    return s->value[lo] + w * (s->value[hi] - s->value[lo]);
}

core_marker_table *core_marker_table_create(size_t n_markers)
{
    core_marker_table *t = calloc(1, sizeof *t);
    if (t)
        t->n_markers = n_markers;
    return t;
}

void core_marker_table_destroy(core_marker_table *t)
{
    if (!t)
        return;
    free(t->time_s);
    free(t->x_px);
    free(t->y_px);
    free(t->x_mm);
    free(t->y_mm);
    free(t->quality);
    free(t);
}

static int grow(double **a, size_t count)
{
    double *p = realloc(*a, count * sizeof *p);
    if (!p)
        return -1;
    *a = p;
    return 0;
}

size_t core_marker_table_append(core_marker_table *t, double time_s)
{
    if (t->n_frames == t->capacity_frames) {
        size_t cap = t->capacity_frames ? 2 * t->capacity_frames : 256;
        size_t cells = cap * (t->n_markers ? t->n_markers : 1);
        if (grow(&t->time_s, cap) || grow(&t->x_px, cells) || grow(&t->y_px, cells) ||
            grow(&t->x_mm, cells) || grow(&t->y_mm, cells) || grow(&t->quality, cells))
            return (size_t)-1;
        t->capacity_frames = cap;
    }
    size_t f = t->n_frames++;
    t->time_s[f] = time_s;
    for (size_t j = 0; j < t->n_markers; j++) {
        size_t k = f * t->n_markers + j;
        t->x_px[k] = t->y_px[k] = t->x_mm[k] = t->y_mm[k] = t->quality[k] = NAN;
    }
    return f;
}
