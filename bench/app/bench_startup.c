/* bench_startup — wall time of short `smalab` invocations (issue 17):
 *   smalab --help                      (goal <= 30 ms)
 *   simulate, 75 s seed unimorph step  (goal <= 0.1 s)
 *   simulate, 40 s linear trapezoid    (goal <= 0.05 s)
 * against, in the same run, `smalab track --help`: the same kind of call
 * that loads the commands module (FFmpeg, OSMesa/LLVM, XGBoost...), i.e.
 * what every call paid before the module split. Median of N runs each, and
 * the least CPU time (user + system, all threads) of a run: on a shared
 * machine the wall clock measures the neighbours too.
 *
 * usage: bench_startup [SMALAB] [N] — default the build tree's smalab, 21. */
#include <fcntl.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#ifndef SMALAB_PROGRAM
#define SMALAB_PROGRAM "smalab"
#endif

extern char **environ;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* One run of argv with stdout and stderr to /dev/null: wall s, -1 on
 * failure; *cpu_s its CPU time. */
static double run_once(char *const *argv, double *cpu_s)
{
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    double t0 = now_s();
    pid_t pid;
    int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0)
        return -1;
    int ws;
    struct rusage ru;
    wait4(pid, &ws, 0, &ru);
    double t = now_s() - t0;
    *cpu_s = (double)(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
             1e-6 * (double)(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
    return WIFEXITED(ws) && WEXITSTATUS(ws) == 0 ? t : -1;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Median wall time of n runs; *cpu_min_s the least CPU time of one. */
static double median_s(char *const *argv, int n, double *cpu_min_s)
{
    double *t = malloc(sizeof *t * (size_t)n), cpu;
    *cpu_min_s = 1e9;
    for (int i = 0; i < n; i++) {
        if ((t[i] = run_once(argv, &cpu)) < 0) {
            free(t);
            return -1;
        }
        *cpu_min_s = cpu < *cpu_min_s ? cpu : *cpu_min_s;
    }
    qsort(t, (size_t)n, sizeof *t, cmp);
    double m = t[n / 2];
    free(t);
    return m;
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

int main(int argc, char **argv)
{
    char *smalab = argc > 1 ? argv[1] : SMALAB_PROGRAM;
    int n = argc > 2 ? atoi(argv[2]) : 21;
    if (n < 1)
        n = 1;
    char dir[] = "/tmp/smalab_bench_startup_XXXXXX";
    if (!mkdtemp(dir))
        return 1;
    char uni[128], lin[128], out_u[128], out_l[128];
    snprintf(uni, sizeof uni, "%s/unimorph.yaml", dir);
    snprintf(lin, sizeof lin, "%s/linear.yaml", dir);
    snprintf(out_u, sizeof out_u, "%s/out_u", dir);
    snprintf(out_l, sizeof out_l, "%s/out_l", dir);
    /* The seed's actuators (core_actuator_defaults, docs/samples.md). */
    write_text(uni, "type: unimorph\n"
                    "sma: {diameter_mm: 0.1, prestrain: 0.0425, wires: 2}\n"
                    "beam: {length_mm: 100, width_mm: 12.7, thickness_mm: 0.102, "
                    "modulus_GPa: 200, density_kg_m3: 7850}\n"
                    "offset_mm: 0.675\n"
                    "markers_mm: [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100]\n");
    write_text(lin, "type: linear\nwire_length_mm: 272\nbias_mass_kg: 0.057\n"
                    "sma: {diameter_mm: 0.1, prestrain: 0.0425, wires: 1}\n"
                    "markers_mm: [0, 272]\n");
    char *help[] = {smalab, "--help", NULL};
    char *module_help[] = {smalab, "track", "--help", NULL};
    char *step[] = {smalab, "simulate", uni, "--waveform",
                    "step:floor=0.038,peak=0.198,start=2,width=10", "--duration", "75", "-o",
                    out_u, NULL};
    char *trap[] = {smalab, "simulate", lin, "--waveform",
                    "trapezoid:floor=0.038,peak=0.198,start=2,rise=8,hold=10,fall=8",
                    "--duration", "40", "-o", out_l, NULL};
    double c_help, c_module, c_step, c_trap;
    double t_help = median_s(help, n, &c_help), t_module = median_s(module_help, n, &c_module);
    double t_step = median_s(step, n, &c_step), t_trap = median_s(trap, n, &c_trap);
    printf("program: %s, median wall of %d runs each (least CPU of a run)\n", smalab, n);
    printf("smalab --help:                          %8.1f ms (CPU %6.1f ms) (goal <= 30 ms)\n",
           1e3 * t_help, 1e3 * c_help);
    printf("smalab track --help (loads the module): %8.1f ms (CPU %6.1f ms)\n", 1e3 * t_module,
           1e3 * c_module);
    printf("ratio --help / track --help:            %8.3f\n", t_help / t_module);
    printf("simulate, 75 s unimorph step:           %8.1f ms (CPU %6.1f ms, 2 threads) "
           "(goal <= 100 ms)\n", 1e3 * t_step, 1e3 * c_step);
    printf("simulate, 40 s linear trapezoid:        %8.1f ms (CPU %6.1f ms) (goal <= 50 ms)\n",
           1e3 * t_trap, 1e3 * c_trap);
    char cmd[200];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return t_help < 0 || t_module < 0 || t_step < 0 || t_trap < 0;
}
