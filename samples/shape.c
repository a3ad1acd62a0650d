/* shape.c — the actuator's shape at wave time t: the strip's centre line
 * through the markers, or the linear rig's wire and bias mass. */
#include "sample_plan.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Catmull-Rom point between p1 and p2 at u in [0, 1]. */
static double catmull_rom(double p0, double p1, double p2, double p3, double u)
{
    return 0.5 * (2 * p1 + (p2 - p0) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u * u +
                  (3 * p1 - p0 - 3 * p2 + p3) * u * u * u);
}

/* The strip's centre line: from inside the clamp along x to marker 0, then
 * a Catmull-Rom curve through the markers (which lie on the beam), the
 * clamp tangent and a straight continuation as the end conditions. */
static void centre_line(const samples_plan *p, samples_shape *sh)
{
    const size_t m = p->act.n_markers;
    const double *mx = sh->st.mx, *my = sh->st.my;
    const double step = 0.5 * p->scene.geom.mm_per_px;
    size_t n = 0;
    sh->x_mm[n] = mx[0] - 0.8, sh->y_mm[n] = my[0], n++;
    for (size_t j = 0; j + 1 < m; j++) {
        double x0 = j > 0 ? mx[j - 1] : mx[0] - (mx[1] - mx[0]), y0 = j > 0 ? my[j - 1] : my[0];
        double x3 = j + 2 < m ? mx[j + 2] : 2 * mx[j + 1] - mx[j];
        double y3 = j + 2 < m ? my[j + 2] : 2 * my[j + 1] - my[j];
        double chord = hypot(mx[j + 1] - mx[j], my[j + 1] - my[j]);
        size_t k_max = (size_t)ceil(chord / step);
        if (k_max < 1)
            k_max = 1;
        for (size_t k = 0; k < k_max && n + 1 < sh->cap; k++) {
            double u = (double)k / (double)k_max;
            sh->x_mm[n] = catmull_rom(x0, mx[j], mx[j + 1], x3, u);
            sh->y_mm[n] = catmull_rom(y0, my[j], my[j + 1], y3, u);
            n++;
        }
    }
    sh->x_mm[n] = mx[m - 1], sh->y_mm[n] = my[m - 1], n++;
    sh->n = n;
}

void samples_shape_at(const samples_plan *p, double t_w, samples_shape *sh)
{
    samples_traj_at(&p->traj, t_w, &sh->st);
    sh->mass_x_mm = NAN;
    if (p->def->linear) {
        double l = p->built.wire_length_m * 1e3 * (1 + sh->st.strain);
        sh->n = 2;
        sh->x_mm[0] = 0, sh->y_mm[0] = 0, sh->x_mm[1] = l, sh->y_mm[1] = 0;
        sh->mass_x_mm = l + 3.0;
        return;
    }
    centre_line(p, sh);
}

int samples_shape_alloc(const samples_plan *p, samples_shape *sh)
{
    memset(sh, 0, sizeof *sh);
    double len_mm = p->act.length_m * 1e3 * 1.2 + 10;
    sh->cap = (size_t)(len_mm / (0.5 * p->scene.geom.mm_per_px)) + 4 * p->act.n_markers + 8;
    sh->x_mm = malloc(2 * sh->cap * sizeof(double));
    sh->st.mx = malloc(2 * p->act.n_markers * sizeof(double));
    if (!sh->x_mm || !sh->st.mx)
        return -1;
    sh->y_mm = sh->x_mm + sh->cap;
    sh->st.my = sh->st.mx + p->act.n_markers;
    return 0;
}

void samples_shape_free(samples_shape *sh)
{
    free(sh->x_mm);
    free(sh->st.mx);
}
