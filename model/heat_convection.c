/* heat_convection.c — air properties and free convection from a thin wire
 * (model-equations.md §2.7, §3.1). Pure functions. */
#include "model.h"

#include <math.h>

/* Çengel & Ghajar, Heat and Mass Transfer, Table A-15, air at 1 atm
 * (spec §3.1): T (°C), k (W/m K), alpha (m²/s), nu (m²/s), Pr. */
static const double AIR_TABLE[][5] = {
    {5, 0.02401, 1.880e-5, 1.382e-5, 0.7350},   {10, 0.02439, 1.944e-5, 1.426e-5, 0.7336},
    {20, 0.02514, 2.074e-5, 1.516e-5, 0.7309},  {30, 0.02588, 2.208e-5, 1.608e-5, 0.7282},
    {40, 0.02662, 2.346e-5, 1.702e-5, 0.7255},  {50, 0.02735, 2.487e-5, 1.798e-5, 0.7228},
    {60, 0.02808, 2.632e-5, 1.896e-5, 0.7202},  {70, 0.02881, 2.780e-5, 1.995e-5, 0.7177},
    {80, 0.02953, 2.931e-5, 2.097e-5, 0.7154},  {90, 0.03024, 3.086e-5, 2.201e-5, 0.7132},
    {100, 0.03095, 3.243e-5, 2.306e-5, 0.7111}, {120, 0.03235, 3.565e-5, 2.522e-5, 0.7073},
    {140, 0.03374, 3.898e-5, 2.745e-5, 0.7041},
};
enum { AIR_ROWS = sizeof AIR_TABLE / sizeof AIR_TABLE[0] };

void model_air_properties(double T_C, model_air *out)
{
    double T = T_C;
    if (!(T > AIR_TABLE[0][0]))
        T = AIR_TABLE[0][0];
    if (T > AIR_TABLE[AIR_ROWS - 1][0])
        T = AIR_TABLE[AIR_ROWS - 1][0];
    int i = 0;
    while (i < AIR_ROWS - 2 && T > AIR_TABLE[i + 1][0])
        i++;
    const double *a = AIR_TABLE[i], *b = AIR_TABLE[i + 1];
    double f = (T - a[0]) / (b[0] - a[0]);
    out->k_W_mK = a[1] + f * (b[1] - a[1]);
    out->alpha_m2_s = a[2] + f * (b[2] - a[2]);
    out->nu_m2_s = a[3] + f * (b[3] - a[3]);
    out->Pr = a[4] + f * (b[4] - a[4]);
    out->beta_per_K = 1.0 / (T_C + 273.15); /* ideal gas at the actual film temperature */
}

static void film_air(const model_sma_params *p, double T_C, model_air *air, double *dT)
{
    model_air_properties(0.5 * (T_C + p->ambient_C), air);
    /* Buoyancy depends on |T - T_E|; the sign of the heat flow is applied
     * by the caller's (T - T_E). */
    *dT = fabs(T_C - p->ambient_C);
}

/* (3.17)-(3.20) */
double model_convection_vertical(const model_sma_params *p, double T_C, double length_m,
                                 double diameter_m)
{
    model_air air;
    double dT;
    film_air(p, T_C, &air, &dT);
    double Pr = air.Pr, l = length_m;
    double Ra = p->gravity_m_s2 * air.beta_per_K * dT * l * l * l
                / (air.nu_m2_s * air.alpha_m2_s); /* (3.20) */
    double Nu = (4.0 / 3.0) * sqrt(sqrt(7.0 * Ra * Pr / (5.0 * (20.0 + 21.0 * Pr))))
                + 4.0 * (272.0 + 315.0 * Pr) * l / (35.0 * (64.0 + 63.0 * Pr) * diameter_m); /* (3.18) */
    return p->mat.convection_scale * Nu * air.k_W_mK / l; /* (3.17), the as-built factor */
}

/* (3.17), (3.21)-(3.24) */
double model_convection_inclined(const model_sma_params *p, double T_C, double phi_rad,
                                 double diameter_m)
{
    model_air air;
    double dT;
    film_air(p, T_C, &air, &dT);
    double Pr = air.Pr, d = diameter_m;
    double Gr = p->gravity_m_s2 * air.beta_per_K * dT * d * d * d
                / (air.nu_m2_s * air.nu_m2_s);                       /* (3.24) */
    double n = 0.25 + 1.0 / (10.0 + 5.0 * pow(Gr * Pr, 0.175));      /* (3.22) */
    double C = 0.671 / pow(1.0 + pow(0.492 / Pr, 9.0 / 16.0), 4.0 / 9.0); /* (3.23) */
    double drive = Gr * Pr * cos(phi_rad);
    if (!(drive > 0.0))
        return 0.0; /* no buoyancy: Nu -> 0 as 2/ln(inf) */
    double Nu = 2.0 / log1p(3.3 / (C * pow(drive, n)));             /* (3.21) */
    return p->mat.convection_scale * Nu * air.k_W_mK / d; /* (3.17), the as-built factor */
}

double model_convection_blend(const model_sma_params *p, double T_C, double phi_rad,
                              double h_vertical_W_m2K, double diameter_m)
{
    const double deg = M_PI / 180.0;
    double phi = fabs(phi_rad);
    if (phi > 95.0 * deg)
        phi = M_PI - phi; /* spec §2.7 [PROPOSAL]: |cos phi| */
    if (phi >= 90.0 * deg)
        return h_vertical_W_m2K;
    if (phi <= 80.0 * deg)
        return model_convection_inclined(p, T_C, phi < 0.0 ? 0.0 : phi, diameter_m);
    double w = (phi - 80.0 * deg) / (10.0 * deg);
    double h_inclined = model_convection_inclined(p, T_C, fmin(phi, 85.0 * deg), diameter_m);
    return (1.0 - w) * h_inclined + w * h_vertical_W_m2K;
}

double model_convection(const model_sma_params *p, double T_C, double phi_rad, double length_m,
                        double diameter_m)
{
    double h_vertical = model_convection_vertical(p, T_C, length_m, diameter_m);
    return model_convection_blend(p, T_C, phi_rad, h_vertical, diameter_m);
}
