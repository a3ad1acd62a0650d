/* cosserat_sections.c — the planar Cosserat rod's sections: its parameters
 * from the actuator, the section properties and the wire's arm at every
 * node (spec §4.1-4.3) and the discrete holders at their nodes (§4.2). The
 * rod itself (time, solves) is cosserat_rod.c; the spatial system it shoots
 * is cosserat_shoot.c. */
#include "beam_internal.h"
#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void model_cosserat_params_from_actuator(model_cosserat_params *p, const core_actuator *a)
{
    memset(p, 0, sizeof *p);
    double A = a->width_m * a->thickness_m;
    double J = a->width_m * a->thickness_m * a->thickness_m * a->thickness_m / 12.0;
    p->length_m = a->length_m;
    p->nodes = 101;
    p->EJ_Nm2 = a->modulus_Pa * J;
    p->rhoA_kg_m = a->density_kg_m3 * A;
    p->rhoJ_kg_m = a->density_kg_m3 * J;
    p->damping_Nm2s = a->damping_bend_Nm2s;
    p->payload_kg = a->payload_kg;
    p->wire_offset_m = a->offset_m;
    p->gravity_m_s2[0] = a->gravity ? 9.81 : 0.0; /* hanging from the clamp: gvec = +g i */
    p->alpha_B = -0.2;
}

void model_cosserat_params_from_layout(model_cosserat_params *p, const core_actuator *a)
{
    model_cosserat_params_from_actuator(p, a);
    p->profile = a->profile;
    p->n_profile = a->n_profile;
    p->modulus_Pa = a->modulus_Pa;
    p->density_kg_m3 = a->density_kg_m3;
    p->segments = a->segments;
    p->n_segments = a->n_segments;
    model_wire_holders_from_actuator(&p->holders, a);
    p->wire_groups_per_segment = a->n_segments && a->wiring == CORE_WIRING_PER_SEGMENT;
    if (a->n_profile) {
        double w, t;
        model_beam_profile_at(a->profile, a->n_profile, 0.0, &w, &t);
        p->EJ_Nm2 = a->modulus_Pa * w * t * t * t / 12.0;
        p->rhoA_kg_m = a->density_kg_m3 * w * t;
        p->rhoJ_kg_m = a->density_kg_m3 * w * t * t * t / 12.0;
    }
}

/* The wire's signed offset at a node (series segments, or glued holders,
 * §4.1-4.2) and its slope; at a node on a segment junction the mean of both
 * sides, which makes the node-to-node trapezoid of the jump exact. */
static double node_arm(const model_cosserat_params *p, double s, double ds, double *slope)
{
    const model_wire_holders *w = &p->holders;
    double end = 0.0;
    *slope = 0.0;
    for (size_t i = 0; i + 1 < p->n_segments; i++) {
        end += p->segments[i].length_m;
        if (fabs(s - end) < 1e-9 * ds && w->glued)
            return 0.5 * (p->segments[i].side + p->segments[i + 1].side) *
                   model_beam_wire_offset(w, p->profile, p->n_profile, NULL, 0, 0.0, s, NULL);
        if (fabs(s - end) < 1e-9 * ds)
            return 0.5 * (p->segments[i].side * p->segments[i].offset_m +
                          p->segments[i + 1].side * p->segments[i + 1].offset_m);
    }
    if (w->glued)
        return model_beam_wire_offset(w, p->profile, p->n_profile, p->segments, p->n_segments,
                                      0.0, s, slope);
    return model_beam_segment_offset(p->segments, p->n_segments, s);
}

/* One wire group per segment (spec §4.3 alternative): the node's group and
 * offset; on a junction node half of each side's offset, each with its own
 * group's tension (the trapezoid of the jump, as node_arm). */
static void group_arm(const model_cosserat_params *p, double s, double ds, double *np)
{
    const model_wire_holders *w = &p->holders;
    double end = 0.0;
    for (size_t i = 0; i < p->n_segments; i++) {
        end += p->segments[i].length_m;
        if (i + 1 < p->n_segments && fabs(s - end) < 1e-9 * ds) {
            double mag = model_beam_wire_offset(w, p->profile, p->n_profile, NULL, 0, 0.0, s, NULL);
            double h0 = p->segments[i].side * (w->glued ? mag : p->segments[i].offset_m);
            double h1 = p->segments[i + 1].side * (w->glued ? mag : p->segments[i + 1].offset_m);
            np[NP_GROUP] = (double)i;
            np[NP_ARM] = 0.5 * h0;
            np[NP_ARM_NEXT] = 0.5 * h1;
            np[NP_ARM_S] = 0.0;
            return;
        }
        if (s < end || i + 1 == p->n_segments) {
            np[NP_GROUP] = (double)i;
            return; /* NP_ARM from node_arm */
        }
    }
}

/* Section properties at every node (spec §4.2): uniform from the scalar
 * fields, or from the profile. */
void cosserat_node_properties(model_cosserat *r)
{
    const model_cosserat_params *p = &r->p;
    double J0 = 0.0;
    for (size_t k = 0; k < r->n; k++) {
        double s = r->ds * (double)k, *np = r->node + k * ROD_PROPS;
        double K = p->EJ_Nm2, rhoA = p->rhoA_kg_m, rhoJ = p->rhoJ_kg_m, B = p->damping_Nm2s;
        if (p->n_profile) {
            double w, t;
            model_beam_profile_at(p->profile, p->n_profile, s, &w, &t);
            double J = w * t * t * t / 12.0;
            J0 = k ? J0 : J;
            K = p->modulus_Pa * J;
            rhoA = p->density_kg_m3 * w * t;
            rhoJ = p->density_kg_m3 * J;
            B = p->damping_Nm2s * J / J0; /* B_k proportional to stiffness (§4.2) */
        }
        np[NP_K] = K;
        np[NP_INV_K] = 1.0 / K;
        np[NP_KU0] = K * p->rest_curvature_per_m;
        np[NP_B] = B;
        np[NP_RHOA] = rhoA;
        np[NP_RHOJ] = rhoJ;
        np[NP_ARM] = np[NP_ARM_S] = np[NP_GROUP] = np[NP_ARM_NEXT] = 0.0;
        if (p->n_segments || p->holders.glued)
            np[NP_ARM] = node_arm(p, s, r->ds, &np[NP_ARM_S]);
        if (p->wire_groups_per_segment)
            group_arm(p, s, r->ds, np);
    }
}

/* Discrete holders at their nearest nodes (spec §4.2), the tip anchor last. */
int cosserat_holder_nodes(model_cosserat *r, core_error *err)
{
    const model_cosserat_params *p = &r->p;
    const model_wire_holders *w = &p->holders;
    size_t n = w->n, last = r->n - 1;
    int at_tip = (size_t)lround(w->at_mm[n - 1] * 1e-3 / r->ds) >= last;
    r->nh = at_tip ? n : n + 1;
    r->hn = malloc(r->nh * sizeof *r->hn);
    r->hh = malloc(r->nh * sizeof *r->hh);
    r->hphi = calloc(r->nh, sizeof *r->hphi);
    r->hP = calloc(2 * (r->nh + 1), sizeof *r->hP);
    if (!r->hn || !r->hh || !r->hphi || !r->hP)
        return core_error_set(err, CORE_EXIT_FAILURE, "Cosserat rod: out of memory");
    for (size_t j = 0; j < r->nh; j++) {
        long k = j + 1 == r->nh ? (long)last : lround(w->at_mm[j] * 1e-3 / r->ds);
        if (k < 1 || k > (long)last || (j && (size_t)k <= r->hn[j - 1]))
            return core_error_set(err, CORE_EXIT_USAGE, "Cosserat rod: holder %zu (%g mm) must "
                                  "be on its own node (spacing %g mm), not at the clamp", j,
                                  w->at_mm[j < n ? j : n - 1], r->ds * 1e3);
        r->hn[j] = (size_t)k;
        r->hh[j] = model_beam_wire_offset(w, p->profile, p->n_profile, p->segments,
                                          p->n_segments, p->wire_offset_m, r->ds * (double)k,
                                          NULL);
    }
    r->hP[0] = 0.0;
    r->hP[1] = model_beam_wire_offset(w, p->profile, p->n_profile, p->segments, p->n_segments,
                                      p->wire_offset_m, 0.0, NULL);
    return 0;
}
