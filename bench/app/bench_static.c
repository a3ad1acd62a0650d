/* bench_static — `smalab simulate --static --sweep` over 100 tapered designs
 * (thickness 0.2 -> 0.1 mm, beam.modulus_GPa 100..199; every design takes the
 * static BVP), end to end with sweep.csv and sweep.png (goal <= 2 s). The
 * baseline, measured in the same run on the same actuator: one design's
 * dynamic run (`simulate --waveform`, a 10 s heating step and 5 s after),
 * the way to a design's answer without --static; printed per design.
 *
 * usage: bench_static */
#include "app.h"
#include "core.h"

#include <stdio.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_s(void)
{
    struct rusage u;
    getrusage(RUSAGE_SELF, &u);
    return (double)u.ru_utime.tv_sec + 1e-6 * (double)u.ru_utime.tv_usec +
           (double)u.ru_stime.tv_sec + 1e-6 * (double)u.ru_stime.tv_usec;
}

static double cpu_used;

/* Wall time of one simulate command; its CPU time goes to cpu_used. */
static double timed(int argc, char **argv)
{
    double t0 = now_s(), c0 = cpu_s();
    int rc = app_cmd_simulate(argc, argv);
    double t = now_s() - t0;
    cpu_used = cpu_s() - c0;
    if (rc)
        fprintf(stderr, "bench_static: simulate exited %d\n", rc);
    return rc ? -1 : t;
}

int main(void)
{
    const char *dir = "/tmp/smalab_bench_static", *yaml = "/tmp/smalab_bench_static/taper.yaml";
    mkdir(dir, 0755);
    FILE *f = fopen(yaml, "w");
    if (!f)
        return perror(yaml), 1;
    fputs("type: unimorph\nbeam:\n  profile_mm: [[0, 12.7, 0.2], [100, 12.7, 0.1]]\n", f);
    fclose(f);
    char *sweep[] = {"simulate", (char *)yaml, "--static", "--sweep", "beam.modulus_GPa=100:199:1",
                     "-o", "/tmp/smalab_bench_static/static"};
    char *dyn[] = {"simulate", (char *)yaml, "--waveform",
                   "step:floor=0.038,peak=0.198,start=0,width=10", "--duration", "15",
                   "-o", "/tmp/smalab_bench_static/dynamic"};
    double t_static = timed(7, sweep), c_static = cpu_used, t_dyn = timed(8, dyn);
    if (t_static < 0 || t_dyn < 0)
        return 1;
    printf("static sweep, 100 tapered designs (BVP), csv + png: %.3f s wall, %.3f s CPU "
           "(goal <= 2 s: %s)\n", t_static, c_static, t_static <= 2.0 ? "met" : "NOT met");
    printf("per design: static %.1f ms, dynamic run of 15 s (baseline) %.1f ms: %.0fx faster\n",
           t_static * 10, t_dyn * 1e3, t_dyn / (t_static / 100));
    return 0;
}
