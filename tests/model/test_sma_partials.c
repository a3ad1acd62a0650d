/* test_sma_partials.c — every analytic partial of the SMA model against a
 * central finite difference (relative error <= 1e-6), and the coupled rates
 * (3.26a,b) against the laws they were derived from: along the flow, the
 * algebraic law (3.1) is conserved and the heat balance (3.13) holds, both
 * evaluated by finite differences of the pure laws. */
#include "check.h"
#include "model.h"

#include <math.h>
#include <stdio.h>

static model_sma_params P;

static double rel(double a, double b)
{
    return fabs(a - b) / fmax(fabs(b), 1e-300);
}

static double xi_at(model_sma_mode mode, double xi0, double T, double s)
{
    model_sma_fraction f;
    model_sma_fraction_of(&P, mode, xi0, T, s, &f);
    return f.xi;
}

static void check_fraction(model_sma_mode mode, double xi0, double T, double s)
{
    model_sma_fraction f;
    model_sma_fraction_of(&P, mode, xi0, T, s, &f);
    double hT = 1e-5, hs = 1e-5 * P.mat.C_A_Pa_per_C;
    double fdT = (xi_at(mode, xi0, T + hT, s) - xi_at(mode, xi0, T - hT, s)) / (2 * hT);
    double fds = (xi_at(mode, xi0, T, s + hs) - xi_at(mode, xi0, T, s - hs)) / (2 * hs);
    char name[160];
    snprintf(name, sizeof name, "%s xi_T (3.9%c) at T=%g sigma=%g MPa xi0=%g (xi=%.4f)",
             model_sma_mode_name(mode), mode == MODEL_SMA_MA ? 'a' : 'c', T, s * 1e-6, xi0, f.xi);
    check_below(name, rel(f.xi_T, fdT), 1e-6);
    snprintf(name, sizeof name, "%s xi_sigma (3.9%c) at T=%g sigma=%g MPa xi0=%g",
             model_sma_mode_name(mode), mode == MODEL_SMA_MA ? 'b' : 'd', T, s * 1e-6, xi0);
    check_below(name, rel(f.xi_sigma, fds), 1e-6);
}

/* The residual of (3.1) and the wire's state at y + h ydot. */
typedef struct point {
    double eps, T, sigma;
} point;

static double law_residual(const model_sma_state *s, point q)
{
    double xi = xi_at(s->mode, s->xi0, q.T, q.sigma);
    return q.sigma - model_sma_stress(&P, q.eps, xi);
}

static void check_rates(model_sma_mode mode, double xi0, double T, double sigma, double eps_rate,
                        double I)
{
    model_sma_state s = {.T_C = T, .mode = mode, .xi0 = xi0};
    double xi = xi_at(mode, xi0, T, sigma);
    /* a strain consistent with (3.1) at this (T, sigma) */
    double eps = P.mat.eps_tr * xi + sigma / model_sma_modulus(&P, xi);
    s.sigma_Pa = sigma;
    model_sma_wire w = {.l0_m = 0.272, .strain = eps, .strain_rate = eps_rate, .current_A = I,
                        .h_c_W_m2K = 148.0};
    model_sma_rates r;
    core_error err;
    core_error_clear(&err);
    if (!check_true("rates evaluate", model_sma_rates_eval(&P, &s, &w, &r, &err) == 0)) {
        printf("%s\n", err.message);
        return;
    }
    double h = 1e-6;
    point p = {eps + h * eps_rate, T + h * r.dT_dt, sigma + h * r.dsigma_dt};
    point m = {eps - h * eps_rate, T - h * r.dT_dt, sigma - h * r.dsigma_dt};
    double dR = (law_residual(&s, p) - law_residual(&s, m)) / (2 * h);
    char name[200];
    snprintf(name, sizeof name, "%s d/dt of (3.1) residual along (3.26a) / |dsigma/dt| "
             "(T=%g, sigma=%g MPa, eps'=%g, I=%g)", model_sma_mode_name(mode), T, sigma * 1e-6,
             eps_rate, I);
    check_below(name, fabs(dR) / fmax(fabs(r.dsigma_dt), 1.0), 1e-6);

    /* (3.13) with every rate by finite differences of the pure laws. */
    const core_sma_params *M = &P.mat;
    double l0 = w.l0_m, v = l0 * eps_rate;
    double dxi = (xi_at(mode, xi0, p.T, p.sigma) - xi_at(mode, xi0, m.T, m.sigma)) / (2 * h);
    double dp = M->diameter_m * (1 - M->nu_P * p.eps), dm = M->diameter_m * (1 - M->nu_P * m.eps);
    double Ap = 0.25 * M_PI * dp * dp, Am = 0.25 * M_PI * dm * dm;
    double d = M->diameter_m * (1 - M->nu_P * eps), A = 0.25 * M_PI * d * d, l = l0 * (1 + eps);
    double work = (Ap * p.sigma * p.eps * l0 - Am * m.sigma * m.eps * l0) / (2 * h);
    double joule = model_sma_resistivity(&P, xi, T) * l * I * I / A;
    double conv = w.h_c_W_m2K * M_PI * d * l * (T - P.ambient_C);
    double lhs = A * l * M->rho_kg_m3 * M->c_p_J_kgK * r.dT_dt;
    double rhs = joule - conv + A * l * M->rho_kg_m3 * M->latent_J_kg * dxi - work;
    snprintf(name, sizeof name, "%s heat balance (3.13) along (3.26b), rel. to Joule", model_sma_mode_name(mode));
    check_below(name, fabs(lhs - rhs) / fmax(joule, 1e-3), 1e-6);
    snprintf(name, sizeof name, "%s dxi/dt (3.7) vs finite difference", model_sma_mode_name(mode));
    check_below(name, fabs(r.dxi_dt - dxi) / fmax(fabs(dxi), 1e-9), 1e-5);
    (void)v;

    /* The solver's guards use the phase-frozen flow; they must agree in sign
     * with the coupled guard of the mode, dT/dt - (dsigma/dt)/C, and
     * dxi/dt = xi_T (coupled guard) (C_As = C_A here). */
    double C = mode == MODEL_SMA_MA ? M->C_A_Pa_per_C : M->C_M_Pa_per_C;
    double coupled = r.dT_dt - r.dsigma_dt / C;
    double frozen = mode == MODEL_SMA_MA ? r.guard_A : r.guard_M;
    model_sma_fraction fr;
    model_sma_fraction_of(&P, mode, xi0, T, sigma, &fr);
    snprintf(name, sizeof name, "%s frozen guard has the coupled guard's sign (%g vs %g)",
             model_sma_mode_name(mode), frozen, coupled);
    check_true(name, (frozen > 0) == (coupled > 0));
    snprintf(name, sizeof name, "%s dxi/dt = xi_T (dT/dt - (dsigma/dt)/C)", model_sma_mode_name(mode));
    check_below(name, fabs(r.dxi_dt - fr.xi_T * coupled) / fmax(fabs(r.dxi_dt), 1e-12), 1e-9);
}

int main(void)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_LINEAR);
    model_sma_params_init(&P, &a.sma, 21.0);
    core_actuator_free(&a); /* the parameters hold copies */

    /* (3.10) E_xi */
    for (double xi = 0.1; xi < 1.0; xi += 0.4) {
        double h = 1e-6;
        double fd = (model_sma_modulus(&P, xi + h) - model_sma_modulus(&P, xi - h)) / (2 * h);
        check_below("E_xi (3.10) vs finite difference", rel(model_sma_modulus_dxi(&P, xi), fd), 1e-6);
    }
    check_near("E(0) = E_A (3.2)", model_sma_modulus(&P, 0.0), P.mat.E_A_Pa, 1e-3);
    check_near("E(1) = E_M (3.2)", model_sma_modulus(&P, 1.0), P.mat.E_M_Pa, 1e-3);

    /* (3.8) with a stress-dependent band (C_As = 10 MPa/C, the spec's
     * sensitivity case) so that dk_A/dsigma is not zero. */
    model_sma_params Pdefault = P;
    P.mat.C_As_Pa_per_C = 10e6;
    for (double s = 0.0; s <= 300e6; s += 150e6) {
        double k, dk, kp, km, dummy, h = 1e3;
        model_sma_growth_rate_A(&P, s, &k, &dk);
        model_sma_growth_rate_A(&P, s + h, &kp, &dummy);
        model_sma_growth_rate_A(&P, s - h, &km, &dummy);
        check_below("dk_A/dsigma (3.8) vs finite difference", rel(dk, (kp - km) / (2 * h)), 1e-6);
    }

    /* (3.9a-d) over the transformation ranges, both k_A laws. */
    for (int pass = 0; pass < 2; pass++) {
        double sigmas[] = {0.0, 73e6, 250e6};
        for (int i = 0; i < 3; i++) {
            double s = sigmas[i];
            double A0 = P.mat.A_pk_C + s / P.mat.C_A_Pa_per_C, M0 = P.mat.M_pk_C + s / P.mat.C_M_Pa_per_C;
            for (double dT = -6.0; dT <= 1.0; dT += 3.5)
                check_fraction(MODEL_SMA_MA, pass ? 1.0 : 0.83, A0 + dT, s);
            for (double dT = -3.0; dT <= 3.0; dT += 3.0)
                check_fraction(MODEL_SMA_AM, pass ? 0.0 : 0.12, M0 + dT, s);
        }
        P = Pdefault;
    }

    /* (3.28) dA_cs/dt: the area is pi d0^2 (1 - nu_P eps)^2/4. */
    {
        model_sma_state s = {.T_C = 50.0, .sigma_Pa = 80e6, .mode = MODEL_SMA_MA, .xi0 = 1.0};
        double epsdot = 0.01;
        model_sma_wire w = {.l0_m = 0.272, .strain = 0.04, .strain_rate = epsdot,
                            .current_A = 0.0, .h_c_W_m2K = 0.0};
        model_sma_rates r;
        core_error err;
        model_sma_rates_eval(&P, &s, &w, &r, &err);
        /* With I = h_c = 0 and xi frozen (martensite tail), P reduces to the
         * power term: sigma eps l0 dA/dt + sigma A v; compare dA/dt via FD. */
        double h = 1e-7, d0 = P.mat.diameter_m, nuP = P.mat.nu_P;
        double Ap = 0.25 * M_PI * pow(d0 * (1 - nuP * (0.04 + h * epsdot)), 2);
        double Am = 0.25 * M_PI * pow(d0 * (1 - nuP * (0.04 - h * epsdot)), 2);
        double dA_fd = (Ap - Am) / (2 * h);
        double dA = -0.5 * M_PI * d0 * d0 * nuP * (1 - nuP * 0.04) * epsdot; /* (3.28) */
        check_below("dA_cs/dt (3.28) vs finite difference", rel(dA, dA_fd), 1e-6);
        check_near("area at eps = 0.04", r.area_m2, 0.25 * M_PI * pow(d0 * (1 - nuP * 0.04), 2), 1e-20);
    }

    /* Coupled rates: heating through M->A, cooling through A->M, with a
     * moving wire in both directions. */
    check_rates(MODEL_SMA_MA, 1.0, 85.0, 73e6, 0.0, 0.198);
    check_rates(MODEL_SMA_MA, 1.0, 86.0, 100e6, -0.01, 0.198);
    check_rates(MODEL_SMA_MA, 0.9, 83.0, 60e6, 0.02, 0.1);
    check_rates(MODEL_SMA_AM, 0.0, 58.0, 73e6, 0.0, 0.038);
    check_rates(MODEL_SMA_AM, 0.05, 60.0, 90e6, 0.01, 0.038);
    check_rates(MODEL_SMA_AM, 0.0, 57.0, 73e6, -0.02, 0.0);

    /* Numerics (spec 2.4): far tails must not overflow or lose xi. */
    model_sma_fraction f;
    model_sma_fraction_MA(&P, 1.0, -200.0, 0.0, &f);
    check_true("MA far cold tail finite, xi = 1", isfinite(f.xi_T) && f.xi == 1.0);
    model_sma_fraction_MA(&P, 1.0, 600.0, 0.0, &f);
    check_true("MA far hot tail finite, xi = 0", isfinite(f.xi_T) && f.xi == 0.0);
    model_sma_fraction_AM(&P, 0.0, 2000.0, 0.0, &f);
    check_true("AM far hot tail finite", isfinite(f.xi_T) && f.xi >= 0.0 && f.xi < 1e-300 + 1e-12);
    model_sma_fraction_AM(&P, 0.0, -2000.0, 0.0, &f);
    check_true("AM far cold tail finite, xi = 1", isfinite(f.xi_T) && fabs(f.xi - 1.0) < 1e-15);
    return check_exit_status();
}
