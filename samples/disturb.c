/* disturb.c — what a real rig adds to a recording, each an option of
 * `smalab sample` (samples_options; all off by default, so the default
 * samples are unchanged):
 *   glint_s        a specular glint beside the clamp marker (light off a
 *                  clamp screw) flickering over the first glint_s seconds;
 *   probe          a dark probe rod, from the top edge, in front of one
 *                  marker (or a wider one over several) from the first frame
 *                  for 0.5 s, withdrawn by 0.6 s;
 *   second_object  a marker-like reflective disc one marker spacing from
 *                  the beam's middle, on the side it bends to;
 *   leave_frame    the view shifted so that the tip marker leaves the top
 *                  edge at the largest bend (plan.c moves the origin);
 *   start_outside  the view shifted so that the tip marker lies past the
 *                  right edge at rest and enters it as the beam bends (plan.c);
 *   camera_lead_s  the camera started that long before the LED (plan.c). */
#include "samples_internal.h"

#include <math.h>
#include <string.h>

#define PROBE_COVER_S 0.5
#define PROBE_GONE_S 0.6

int samples_disturb_any(const samples_options *o)
{
    return o->glint_s > 0 || o->probe || o->second_object || o->leave_frame ||
           o->start_outside || o->camera_lead_s > 0;
}

/* Unit vectors of the beam's x axis and of its bending side in the image. */
static void beam_axes(const samples_scene_config *c, double ax[2], double side[2])
{
    double a = c->geom.axis_angle_rad;
    ax[0] = cos(a), ax[1] = sin(a);
    side[0] = sin(a), side[1] = -cos(a);
}

static double spacing_px(const double *rest_px, size_t n, size_t j)
{
    size_t k = j + 1 < n ? j + 1 : j - 1;
    return hypot(rest_px[2 * k] - rest_px[2 * j], rest_px[2 * k + 1] - rest_px[2 * j + 1]);
}

void samples_disturb_frame(const samples_options *o, const samples_scene_config *c,
                           const double *rest_px, size_t n_markers, double t_v,
                           samples_rng *rng, samples_extras *ex)
{
    memset(ex, 0, sizeof *ex);
    double ax[2], side[2], R = c->marker_radius_px;
    beam_axes(c, ax, side);
    /* The glint: as bright and as small as a marker at its brightest, a
     * little more than a marker diameter from the clamp marker, lit in
     * about two frames of three. */
    double u = samples_rng_uniform(rng), v = samples_rng_uniform(rng);
    if (t_v < o->glint_s && u < 0.65) {
        double *g = ex->spot[ex->n_spots++];
        g[0] = rest_px[0] - 0.8 * R * ax[0] + 2.0 * R * side[0];
        g[1] = rest_px[1] - 0.8 * R * ax[1] + 2.0 * R * side[1];
        g[2] = 0.7 * R;
        g[3] = 150.0 + 300.0 * v;
    }
    if (o->probe && o->probe_marker < n_markers && t_v < PROBE_GONE_S) {
        size_t last = o->probe_last_marker > o->probe_marker && o->probe_last_marker < n_markers
                          ? o->probe_last_marker : o->probe_marker;
        const double *m = rest_px + 2 * o->probe_marker, *l = rest_px + 2 * last;
        double reach = fmax(m[1], l[1]) + 2.5 * R; /* the rod's end, below the markers */
        if (t_v > PROBE_COVER_S)
            reach -= (reach + 1) * (t_v - PROBE_COVER_S) / (PROBE_GONE_S - PROBE_COVER_S);
        ex->probe = 1;
        ex->probe_rect[0] = fmin(m[0], l[0]) - 1.8 * R;
        ex->probe_rect[1] = -1;
        ex->probe_rect[2] = fmax(m[0], l[0]) + 1.8 * R;
        ex->probe_rect[3] = reach;
    }
    if (o->second_object) {
        size_t j = n_markers / 2;
        double d = spacing_px(rest_px, n_markers, j);
        ex->disc[ex->n_discs][0] = rest_px[2 * j] + 0.3 * d * ax[0] + d * side[0];
        ex->disc[ex->n_discs][1] = rest_px[2 * j + 1] + 0.3 * d * ax[1] + d * side[1];
        ex->n_discs++;
    }
}

void samples_disturb_visible(const samples_scene_config *c, const samples_extras *ex,
                             const double *marker_px, size_t n_markers, int *visible)
{
    double R = c->marker_radius_px + 0.5;
    for (size_t j = 0; j < n_markers; j++) {
        double x = marker_px[2 * j], y = marker_px[2 * j + 1];
        int in = x >= R && y >= R && x <= c->width - 1 - R && y <= c->height - 1 - R;
        if (ex->probe) {
            const double *r = ex->probe_rect;
            double dx = fmax(fmax(r[0] - x, x - r[2]), 0), dy = fmax(fmax(r[1] - y, y - r[3]), 0);
            in = in && hypot(dx, dy) > R;
        }
        visible[j] = in;
    }
}
