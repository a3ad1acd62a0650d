/* `smalab simulate` of a series actuator wired per segment writes every wire
 * group into sma_state.csv (a leading `segment` column); with two equal
 * segments on opposite sides the two groups must carry the same states
 * while the beam is quasi-static (mirror symmetry of the section cut: the
 * same |moment| T h bends both segments alike; only inertia, in transients,
 * tells the clamp-side segment from the tip-side one), and a continuously
 * wired one keeps the 5-column file. --static solves discrete holders by the
 * static BVP (alone and in a --sweep) and refuses per-segment wiring (one
 * tension per group) with exit 2 naming the key.
 * usage: test_app_simulate PATH/TO/smalab */
#include "check.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

enum { MAX_ROWS = 4096 };

static const char *smalab;
static char dir[] = "/tmp/smalab-app-series-XXXXXX";

/* Runs `smalab simulate YAML ARGS -o OUT` in `dir`; its exit status. */
static int run_simulate(const char *yaml, const char *args, const char *out)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "cd %s && %s simulate %s %s -o %s >/dev/null 2>stderr.txt", dir,
             smalab, yaml, args, out);
    int ws = system(cmd);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
}

static int simulate(const char *yaml, const char *out)
{
    return run_simulate(yaml, "--waveform step:floor=0.038,peak=0.198,start=0.5,width=2 "
                              "--duration 3", out);
}

static int stderr_has(const char *text)
{
    return check_file_has(dir, "stderr.txt", text);
}

typedef struct row {
    int segment;
    double time_s, temperature_C, stress_MPa, xi;
} row;

/* Reads OUT/sma_state.csv: its header line into `header`, the rows into
 * `rows` (segment 0 when the file has no segment column); the row count. */
static size_t read_state(const char *out, char *header, size_t header_size, row *rows)
{
    char path[512], line[512];
    snprintf(path, sizeof path, "%s/%s/sma_state.csv", dir, out);
    FILE *fp = fopen(path, "r");
    if (!fp || !fgets(header, (int)header_size, fp)) {
        if (fp)
            fclose(fp);
        return 0;
    }
    int by_segment = strncmp(header, "segment,", 8) == 0;
    size_t n = 0;
    while (n < MAX_ROWS && fgets(line, sizeof line, fp)) {
        row *r = &rows[n];
        r->segment = 0;
        int ok = by_segment ? sscanf(line, "%d,%lf,%lf,%lf,%lf", &r->segment, &r->time_s,
                                     &r->temperature_C, &r->stress_MPa, &r->xi) == 5
                            : sscanf(line, "%lf,%lf,%lf,%lf", &r->time_s, &r->temperature_C,
                                     &r->stress_MPa, &r->xi) == 4;
        n += ok;
    }
    fclose(fp);
    return n;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s PATH/TO/smalab\n", argv[0]);
        return 2;
    }
    smalab = argv[1];
    if (!mkdtemp(dir))
        return 1;
    const char *segments = "segments: [{length_mm: 50, offset_mm: 0.675, side: +1},\n"
                           "           {length_mm: 50, offset_mm: 0.675, side: -1}]\n";
    char text[512];
    snprintf(text, sizeof text, "type: series\nwiring: per_segment\n%s", segments);
    check_write_file(dir, "per_segment.yaml", text);
    snprintf(text, sizeof text, "type: series\n%s", segments);
    check_write_file(dir, "continuous.yaml", text);

    static row rows[MAX_ROWS];
    char header[256];
    check_true("per_segment simulate exits 0", simulate("per_segment.yaml", "ps") == 0);
    size_t n = read_state("ps", header, sizeof header, rows);
    check_true("per_segment sma_state.csv starts with a segment column",
               strcmp(header, "segment,time_s,temperature_C,stress_MPa,martensite_fraction,mode\n") == 0);
    size_t half = n / 2;
    check_true("two groups of equal length", n > 2 && n % 2 == 0 && rows[0].segment == 1 &&
                                                 rows[half - 1].segment == 1 &&
                                                 rows[half].segment == 2 && rows[n - 1].segment == 2);
    double dT = 0, dsigma = 0, dxi = 0, dt = 0, peak_sigma = 0;
    for (size_t i = 0; i < half && n > 2; i++) {
        const row *a = &rows[i], *b = &rows[half + i];
        dt = fmax(dt, fabs(a->time_s - b->time_s));
        peak_sigma = fmax(peak_sigma, a->stress_MPa);
        if (a->time_s < 1.5 || a->time_s > 2.5) /* the heating plateau, past the jump */
            continue;
        dT = fmax(dT, fabs(a->temperature_C - b->temperature_C));
        dsigma = fmax(dsigma, fabs(a->stress_MPa - b->stress_MPa));
        dxi = fmax(dxi, fabs(a->xi - b->xi));
    }
    check_below("groups sampled at the same times (s)", dt, 1e-12);
    check_true("the wire is loaded (peak stress > 50 MPa)", peak_sigma > 50);
    check_below("mirror groups, plateau: temperature difference (C)", dT, 1e-2);
    check_below("mirror groups, plateau: stress difference (MPa)", dsigma, 0.05);
    check_below("mirror groups, plateau: martensite fraction difference", dxi, 1e-3);

    check_true("continuous simulate exits 0", simulate("continuous.yaml", "cont") == 0);
    n = read_state("cont", header, sizeof header, rows);
    check_true("continuous sma_state.csv keeps the five columns",
               n > 2 && strcmp(header, "time_s,temperature_C,stress_MPa,martensite_fraction,mode\n") == 0);

    check_write_file(dir, "holders.yaml", "type: unimorph\nholders_mm: [25, 50, 75, 100]\n");
    char path[600];
    check_true("--static with holders_mm exits 0", run_simulate("holders.yaml", "--static", "h") == 0);
    snprintf(path, sizeof path, "%s/h", dir);
    check_true("... by the static BVP (static.json method)",
               check_file_has(path, "static.json", "\"method\":\t\"bvp\""));
    check_true("--static --sweep of discrete holders exits 0",
               run_simulate("holders.yaml", "--static --sweep beam.thickness_mm=0.1:0.2:0.05", "hs") == 0);
    snprintf(path, sizeof path, "%s/hs", dir);
    check_true("... three BVP designs in sweep.csv",
               check_file_has(path, "sweep.csv", "tip_angle_deg,force_total_N,method\n0.1,") &&
               check_file_has(path, "sweep.csv", ",bvp\n0.2,"));
    check_write_file(dir, "perseg.yaml", "type: series\nwiring: per_segment\n"
                                         "segments: [{length_mm: 50}, {length_mm: 50, side: -1}]\n");
    check_true("--static with wiring: per_segment exits 2",
               run_simulate("perseg.yaml", "--static", "p") == 2);
    check_true("... naming per_segment", stderr_has("per_segment"));
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return check_exit_status();
}
