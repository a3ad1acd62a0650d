/* test_heat_convection.c — air properties against the rows of Çengel &
 * Ghajar Table A-15 (spec §3.1), the convection laws against the spec's
 * independent check values (§2.7), the choice of law by inclination, and
 * the resistivity law (3.14)-(3.16) against the spec's datasheet cross-check. */
#include "check.h"
#include "model.h"

#include <math.h>

int main(void)
{
    model_air air;
    model_air_properties(30.0, &air);
    check_near("k_air(30 C) row", air.k_W_mK, 0.02588, 1e-9);
    check_near("nu_air(30 C) row", air.nu_m2_s, 1.608e-5, 1e-12);
    check_near("alpha_air(30 C) row", air.alpha_m2_s, 2.208e-5, 1e-12);
    check_near("Pr(30 C) row", air.Pr, 0.7282, 1e-9);
    check_near("beta(30 C) = 1/T", air.beta_per_K, 3.299e-3, 1e-6);
    model_air_properties(100.0, &air);
    check_near("k_air(100 C) row", air.k_W_mK, 0.03095, 1e-9);
    model_air_properties(45.0, &air);
    check_near("k_air(45 C) midway 40/50", air.k_W_mK, 0.5 * (0.02662 + 0.02735), 1e-9);
    check_near("nu_air(45 C) midway", air.nu_m2_s, 0.5 * (1.702e-5 + 1.798e-5), 1e-12);
    model_air_properties(130.0, &air);
    check_near("k_air(130 C) midway 120/140", air.k_W_mK, 0.5 * (0.03235 + 0.03374), 1e-9);
    model_air_properties(-20.0, &air);
    check_near("clamped below the table", air.k_W_mK, 0.02401, 1e-9);

    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_LINEAR);
    model_sma_params P;
    model_sma_params_init(&P, &a.sma, 21.0);
    core_actuator_free(&a); /* the parameters hold copies */
    const double d = 1e-4, l = 0.272, deg = M_PI / 180.0;
    /* Spec §2.7 check values (rounded to 1 W/m²K). */
    check_near("vertical h_c at 30 C", model_convection_vertical(&P, 30.0, l, d), 137.0, 1.0);
    check_near("vertical h_c at 80 C", model_convection_vertical(&P, 80.0, l, d), 148.0, 1.0);
    check_near("vertical h_c at 100 C", model_convection_vertical(&P, 100.0, l, d), 152.0, 1.0);
    check_near("vertical h_c at 80 C, l = 0.1 m (149.5)", model_convection_vertical(&P, 80.0, 0.1, d), 149.5, 1.0);
    check_near("inclined h_c at 80 C, 0 deg", model_convection_inclined(&P, 80.0, 0.0, d), 147.0, 1.0);
    check_near("inclined h_c at 80 C, 45 deg (142.7)", model_convection_inclined(&P, 80.0, 45 * deg, d), 142.7, 1.0);
    check_near("inclined h_c at 80 C, 85 deg", model_convection_inclined(&P, 80.0, 85 * deg, d), 121.0, 1.0);
    /* convection_scale multiplies both laws (the as-built factor smalab fit identifies). */
    model_sma_params Q = P;
    Q.mat.convection_scale = 0.95;
    check_near("convection_scale 0.95 on the vertical law", model_convection_vertical(&Q, 80.0, l, d),
               0.95 * model_convection_vertical(&P, 80.0, l, d), 1e-12);
    check_near("convection_scale 0.95 on the inclined law", model_convection(&Q, 80.0, 45 * deg, l, d),
               0.95 * model_convection(&P, 80.0, 45 * deg, l, d), 1e-12);
    /* Choice by inclination (spec §2.7). */
    double hv = model_convection_vertical(&P, 80.0, l, d);
    check_near("90 deg uses the vertical law", model_convection(&P, 80.0, 90 * deg, l, d), hv, 1e-12);
    check_near("93 deg uses the vertical law", model_convection(&P, 80.0, 93 * deg, l, d), hv, 1e-12);
    check_near("100 deg folds to 80 deg inclined", model_convection(&P, 80.0, 100 * deg, l, d),
               model_convection_inclined(&P, 80.0, 80 * deg, d), 1e-12);
    check_near("30 deg uses the inclined law", model_convection(&P, 80.0, 30 * deg, l, d),
               model_convection_inclined(&P, 80.0, 30 * deg, d), 1e-12);
    check_near("no temperature difference: no free convection",
               model_convection_inclined(&P, 21.0, 0.0, d), 0.0, 1e-12);
    check_true("vertical law finite at zero temperature difference",
               isfinite(model_convection_vertical(&P, 21.0, l, d)));
    /* Lumped time constant rho c_p d/(4 h) ~ 0.90 s at h = 150 (spec 2.17). */
    check_near("thermal time constant", P.mat.rho_kg_m3 * P.mat.c_p_J_kgK * d / (4 * 150.0), 0.90, 0.005);

    /* (3.14)-(3.16): spec 2.1 quotes rho_eM(21 C) = 79.7 and rho_eA(80 C) = 73.4 uOhm cm. */
    check_near("rho_e martensite at 21 C (uOhm cm)", model_sma_resistivity(&P, 1.0, 21.0) * 1e8, 79.7, 0.05);
    check_near("rho_e austenite at 80 C (uOhm cm)", model_sma_resistivity(&P, 0.0, 80.0) * 1e8, 73.4, 0.05);
    check_near("rho_e mixture (3.14)", model_sma_resistivity(&P, 0.25, 50.0),
               0.25 * (7.69e-7 + 1.34e-9 * 50) + 0.75 * (7.07e-7 + 3.4e-10 * 50), 1e-18);
    return check_exit_status();
}
