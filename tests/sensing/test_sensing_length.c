/* The length theory (model-equations.md §4.4) on a uniform synthetic wire. */
#include "check.h"
#include "sensing.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

/* Voltage over a wire length `l` of a uniform wire: V = I rho_e l / A_cs. */
static double wire_voltage(double current_A, double rho_Ohm_m, double area_m2, double l_m)
{
    return current_A * rho_Ohm_m * l_m / area_m2;
}

/* A linear recording whose wire slides through probes fixed in space
 * (spans 0-100 mm and 100-200 mm of wire), shortening by up to 12 mm while its
 * resistivity changes: the baseline must follow the tracked tip exactly. */
static void test_linear_baseline(void)
{
    char dir[128], path[256];
    snprintf(dir, sizeof dir, "/tmp/smalab_test_sensing_length_%d", (int)getpid());
    mkdir(dir, 0755);
    snprintf(path, sizeof path, "%s/signals.csv", dir);
    FILE *s = fopen(path, "w");
    snprintf(path, sizeof path, "%s/markers.csv", dir);
    FILE *m = fopen(path, "w");
    fprintf(s, "frame,time_s,current_A,total,tap1,tap2\n");
    fprintf(m, "frame,time_s,marker,x_px,y_px,x_mm,y_mm,quality\n");
    const double area = M_PI * 1e-8 / 4.0;
    for (int k = 0; k < 200; k++) {
        double t = 0.05 * k, I = 0.1 + 0.05 * sin(t);
        double l = 0.2836 - 0.012 * (1.0 - cos(0.5 * t)) / 2.0; /* m */
        double rho = 76.9e-8 - 6e-8 * (1.0 - cos(0.5 * t)) / 2.0;
        fprintf(s, "%d,%.10g,%.10g,%.12g,%.12g,%.12g\n", k, t, I,
                wire_voltage(I, rho, area, l), wire_voltage(I, rho, area, 0.1),
                wire_voltage(I, rho, area, 0.1));
        fprintf(m, "%d,%.10g,0,0,0,0,0,0.1\n%d,%.10g,1,0,0,%.12g,0,0.1\n", k, t, k, t,
                l * 1e3 + 15.0);
    }
    fclose(s);
    fclose(m);
    const double taps_mm[3] = {0.0, 100.0, 200.0};
    sensing_scores sc;
    core_error err;
    core_error_clear(&err);
    check_true("linear baseline runs", sensing_linear_baseline(dir, taps_mm, 3, &sc, &err) == 0);
    check_near("linear baseline tip RMSE on sliding probes (mm)", sc.tip_rmse_mm, 0.0, 1e-6);
    check_true("linear baseline scored every frame", sc.frames == 200);
    char cmd[200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        printf("     could not remove %s\n", dir);
}

int main(void)
{
    test_linear_baseline();
    const double l0 = 0.272, d = 1e-4;
    /* A stretched, hot, austenitic wire and a cold martensitic one: the length
     * follows whatever the resistivity, area and current. */
    const double states[][4] = {/* strain, rho (Ohm m), diameter scale, current (A) */
                                {0.0425, 76.9e-8, 1.0, 0.038},
                                {0.0100, 70.7e-8, 0.99, 0.198},
                                {-0.002, 73.0e-8, 1.01, 0.120}};
    for (int s = 0; s < 3; s++) {
        double l = l0 * (1.0 + states[s][0]);
        double area = M_PI * pow(d * states[s][2], 2) / 4.0;
        double vt = wire_voltage(states[s][3], states[s][1], area, l);
        double lp = 0.010; /* sliding probes fixed in space: a known wire length */
        double vp = wire_voltage(states[s][3], states[s][1], area, lp);
        check_near("length from one probe pair (m)", sensing_wire_length_m(lp, vt, vp), l,
                   1e-15);
        check_near("strain from one probe pair", sensing_wire_strain(lp, vt, vp, l0),
                   states[s][0], 1e-14);
        sensing_probe probes[3] = {{0.010, 0, vp, 0},
                                   {0.050, 0, wire_voltage(states[s][3], states[s][1], area, 0.05), 0},
                                   {0.100, 0, wire_voltage(states[s][3], states[s][1], area, 0.1), 0}};
        sensing_length_estimate e;
        core_error err;
        core_error_clear(&err);
        check_true("weighted estimate succeeds",
                   sensing_length_weighted(probes, 3, vt, 0.0, l0, &e, &err) == 0);
        check_near("weighted length, exact pairs (m)", e.length_m, l, 1e-15);
        check_near("weighted strain, exact pairs", e.strain, states[s][0], 1e-14);
        check_near("uncertainty of exact data (m)", e.length_sigma_m, 0.0, 0.0);
    }

    /* Error propagation of §4.4 for one pair: dl/l = sqrt(sum of squares). */
    core_error err;
    core_error_clear(&err);
    sensing_probe one = {0.010, 1e-5, 0.2, 1e-3};
    sensing_length_estimate e;
    sensing_length_weighted(&one, 1, 5.44, 2e-3, 0.272, &e, &err);
    double l = 0.010 * 5.44 / 0.2;
    double rel = sqrt(pow(1e-5 / 0.010, 2) + pow(1e-3 / 0.2, 2) + pow(2e-3 / 5.44, 2));
    check_near("one-pair length", e.length_m, l, 1e-15);
    check_near("one-pair uncertainty = l sqrt(sum of squares)", e.length_sigma_m, l * rel, 1e-15);

    /* Two pairs with the same fixed voltage resolution: the long pair (10x l_p,
     * 10x V_p) has 1/10 the relative error, so 100x the weight (§4.4 "large
     * known distances"). Estimates deliberately disagree to see the weights. */
    sensing_probe two[2] = {{0.010, 0, 0.2, 1e-3}, {0.100, 0, 2.1, 1e-3}};
    double l_short = 0.010 * 5.44 / 0.2, l_long = 0.100 * 5.44 / 2.1;
    double w_short = 1.0 / pow(1e-3 / 0.2, 2), w_long = 1.0 / pow(1e-3 / 2.1, 2);
    double want = (w_short * l_short + w_long * l_long) / (w_short + w_long);
    sensing_length_weighted(two, 2, 5.44, 0.0, 0.272, &e, &err);
    check_near("inverse-variance weighted mean", e.length_m, want, 1e-15);
    check_near("combined uncertainty", e.length_sigma_m, want * sqrt(1.0 / (w_short + w_long)),
               1e-15);
    check_true("long pair dominates", fabs(e.length_m - l_long) < fabs(e.length_m - l_short) / 50);

    /* Zero probe voltage: no estimate, a clear error. */
    sensing_probe dead = {0.010, 0, 0.0, 0};
    core_error_clear(&err);
    check_true("zero probe voltage is an error",
               sensing_length_weighted(&dead, 1, 5.0, 0, 0.272, &e, &err) != 0 &&
                   err.status == CORE_EXIT_FAILURE);
    check_true("zero voltage gives NaN length", isnan(sensing_wire_length_m(0.01, 5.0, 0.0)));
    return check_exit_status();
}
