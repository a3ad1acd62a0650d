/* `smalab sensing predict MODEL --stream` fed a power-log export as the
 * logger wrote it: the N6705 CSV export of a rendered recording (its
 * preamble, "Sample,"Volt avg 1","Curr avg 1",..." and CRLF-free rows) with
 * --channels naming the recording folder, and the same samples as a 14585A
 * export (CRLF, "Time,File1 Instrument A Channel 1 Current Avg,...") with an
 * inline --channels list. Reference: the same samples converted here (t =
 * (Sample - trigger sample) x interval, interfaces.md §1; columns by the
 * recording.yaml channels) to signals.csv-style names; every prediction must
 * be identical. Bad input: an export without --channels, a channel the
 * export lacks (exit 2 naming it), a line that does not parse (its line
 * number, the stream goes on), lines longer than the 8192-byte limit (each
 * reported and skipped whole, the later line numbers still the file's; a
 * row of exactly 8192 bytes kept) and an over-long header line (exit 2).
 * usage: test_app_sensing_stream PATH/TO/smalab */
#include "check.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

static const char *smalab;
static char base[] = "/tmp/smalab-app-stream-XXXXXX";

static int sh(const char *cmd)
{
    int ws = system(cmd);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
}

static int run(const char *args, const char *in, const char *out)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "%s %s <%s >%s 2>>%s/stderr.txt", smalab, args, in, out, base);
    return sh(cmd);
}

/* Index of the field called `name` in a header split at commas (quotes
 * dropped), or -1. */
static int field_index(char *header, const char *name)
{
    int i = 0;
    for (char *save = NULL, *f = strtok_r(header, ",\r\n", &save); f;
         f = strtok_r(NULL, ",\r\n", &save), i++) {
        if (*f == '"')
            f++;
        size_t n = strlen(f);
        if (n && f[n - 1] == '"')
            f[--n] = '\0';
        if (!strcmp(f, name))
            return i;
    }
    return -1;
}

/* The N6705 export `path` as time_s,current_A,total,tap1,tap2 (channels of
 * `smalab sample`: current 1, total 1, tap1 2, tap2 3) into `named`, and as a
 * 14585A export into `k14585a` with a bad line after `bad_after` rows.
 * Returns the data rows, 0 on a format surprise. */
static size_t convert(const char *path, const char *named, const char *k14585a, size_t bad_after)
{
    FILE *in = fopen(path, "r"), *a = fopen(named, "w"), *b = fopen(k14585a, "w");
    char line[4096];
    double interval = 0, trigger = 0;
    int col[4] = {-1, -1, -1, -1};
    size_t rows = 0;
    static const char *const NAMES[4] = {"Curr avg 1", "Volt avg 1", "Volt avg 2", "Volt avg 3"};
    while (in && a && b && fgets(line, sizeof line, in)) {
        if (sscanf(line, "\"Sample interval: %lf", &interval) == 1 ||
            sscanf(line, "\"Trigger sample: %lf", &trigger) == 1)
            continue;
        if (!strncmp(line, "Sample,", 7)) {
            for (int c = 0; c < 4; c++) {
                char copy[4096];
                snprintf(copy, sizeof copy, "%s", line);
                col[c] = field_index(copy, NAMES[c]);
            }
            fprintf(a, "time_s,current_A,total,tap1,tap2\n");
            fprintf(b, "14585A Exported Waveform\r\nSampling Period:%.17g\r\n"
                       "Date:09/01/2020 16:19:49\r\nTime,File1 Instrument A Channel 1 Current Avg,"
                       "File1 Instrument A Channel 1 Voltage Avg,File1 Instrument A Channel 2 "
                       "Voltage Avg,File1 Instrument A Channel 3 Voltage Avg\r\n", interval);
            continue;
        }
        if (col[0] < 0 || !(interval > 0))
            continue;
        double f[16];
        int n = 0;
        for (char *save = NULL, *t = strtok_r(line, ",\r\n", &save); t && n < 16;
             t = strtok_r(NULL, ",\r\n", &save))
            f[n++] = strtod(t, NULL);
        if (n < 4)
            continue;
        double t = (f[0] - trigger) * interval;
        fprintf(a, "%.17g,%.17g,%.17g,%.17g,%.17g\n", t, f[col[0]], f[col[1]], f[col[2]],
                f[col[3]]);
        fprintf(b, "%.17g,%.17g,%.17g,%.17g,%.17g\r\n", t, f[col[0]], f[col[1]], f[col[2]],
                f[col[3]]);
        if (++rows == bad_after)
            fprintf(b, "0.5,not-a-number,1,2,3\r\n");
    }
    int ok = in && a && b && col[0] >= 0 && col[1] >= 0 && col[2] >= 0 && col[3] >= 0;
    if (in)
        fclose(in);
    if (a)
        fclose(a);
    if (b)
        fclose(b);
    return ok ? rows : 0;
}

/* The named stream `named` with lines longer than the 8192-byte limit (its
 * line end included) among its rows: line 7 (20000 bytes of row-like
 * fields), line 8 the sixth row padded with spaces to exactly 8192 bytes
 * (kept), line 9 of 8193 bytes, and a bad number at line 14 (after the
 * tenth row). 0 on a short or missing input. */
static int with_long_lines(const char *named, const char *out)
{
    FILE *in = fopen(named, "r"), *o = fopen(out, "w");
    char line[4096];
    int row = 0, ok = in && o;
    while (ok && fgets(line, sizeof line, in)) {
        size_t len = strlen(line);
        if (row == 6) {
            for (int k = 0; k < 2000; k++)
                fputs("0.5,1,2,3,", o);
            fputs("\n", o);
            line[--len] = '\0';
            fprintf(o, "%s%*s\n", line, (int)(8191 - len), "");
            fprintf(o, "%s%*s\n", line, (int)(8192 - len), "");
        } else {
            fputs(line, o);
        }
        if (row++ == 10)
            fputs("0.5,not-a-number,1,2,3\n", o);
    }
    ok = ok && row > 20;
    if (in)
        fclose(in);
    if (o)
        fclose(o);
    return ok;
}

/* Lines of two prediction outputs that differ outside latency_us (the last
 * field); SIZE_MAX when a file is missing or the line counts differ. */
static size_t differing_lines(const char *p, const char *q, size_t *lines)
{
    FILE *a = fopen(p, "r"), *b = fopen(q, "r");
    char la[1024], lb[1024];
    size_t diff = 0;
    *lines = 0;
    while (a && b) {
        char *ga = fgets(la, sizeof la, a), *gb = fgets(lb, sizeof lb, b);
        if (!ga || !gb) {
            diff += ga != gb ? (size_t)-1 / 2 : 0;
            break;
        }
        char *ca = strrchr(la, ','), *cb = strrchr(lb, ',');
        if (ca)
            *ca = '\0';
        if (cb)
            *cb = '\0';
        diff += strcmp(la, lb) != 0;
        (*lines)++;
    }
    if (!a || !b)
        diff = (size_t)-1;
    if (a)
        fclose(a);
    if (b)
        fclose(b);
    return diff;
}

int main(int argc, char **argv)
{
    if (argc < 2 || !mkdtemp(base))
        return 1;
    smalab = argv[1];
    char cmd[4096], step[600], sine[600], model[600], p[6][700];
    snprintf(step, sizeof step, "%s/unimorph-step", base);
    snprintf(sine, sizeof sine, "%s/unimorph-sine", base);
    snprintf(model, sizeof model, "%s/model", base);
    const char *opts = "--duration 4 --size 320x256 --fps 50";
    snprintf(cmd, sizeof cmd, "%s sample unimorph-step -o %s %s --log n6705-csv >/dev/null 2>&1",
             smalab, step, opts);
    check_true("sample step (N6705 CSV export)", sh(cmd) == 0);
    snprintf(cmd, sizeof cmd, "%s sample unimorph-sine -o %s %s >/dev/null 2>&1", smalab, sine,
             opts);
    check_true("sample sine", sh(cmd) == 0);
    snprintf(cmd, sizeof cmd, "%s sensing train %s %s -o %s --physics off --algorithms forest "
             ">/dev/null 2>&1", smalab, step, sine, model);
    check_true("sensing train --physics off", sh(cmd) == 0);

    const char *names[6] = {"datalog.csv", "named.csv", "k14585a.csv", "out_named.csv",
                            "out_n6705.csv", "out_14585a.csv"};
    for (int i = 0; i < 6; i++)
        snprintf(p[i], sizeof p[i], "%s/%s", i ? base : step, names[i]);
    size_t bad_after = 10, rows = convert(p[0], p[1], p[2], bad_after);
    printf("     %zu samples in the N6705 export\n", rows);
    check_true("the export converts (its header has Curr avg 1, Volt avg 1..3)", rows > 1000);

    char args[2048];
    snprintf(args, sizeof args, "sensing predict %s --stream", model);
    check_true("stream, signals.csv-style names", run(args, p[1], p[3]) == 0);
    snprintf(args, sizeof args, "sensing predict %s --stream --channels %s", model, step);
    check_true("stream, N6705 export + --channels RECORDING", run(args, p[0], p[4]) == 0);
    snprintf(args, sizeof args, "sensing predict %s --stream --channels "
             "current=1,total=1,tap1=2,tap2=3", model);
    check_true("stream, 14585A export + inline --channels", run(args, p[2], p[5]) == 0);
    size_t lines = 0;
    check_true("N6705 export: every prediction = the named stream's",
               differing_lines(p[3], p[4], &lines) == 0 && lines == rows + 1);
    check_true("14585A export: every prediction = the named stream's",
               differing_lines(p[3], p[5], &lines) == 0 && lines == rows + 1);
    snprintf(cmd, sizeof cmd, "grep -q 'stdin:%zu: field 2 .not-a-number. is not a number' "
             "%s/stderr.txt", 4 + bad_after + 1, base);
    check_true("a bad export line: its line number on stderr", sh(cmd) == 0);

    char long_in[700], long_out[700], long_head[700];
    snprintf(long_in, sizeof long_in, "%s/long_lines.csv", base);
    snprintf(long_out, sizeof long_out, "%s/out_long_lines.csv", base);
    check_true("the named stream with over-long lines is written", with_long_lines(p[1], long_in));
    snprintf(args, sizeof args, "sensing predict %s --stream", model);
    check_true("stream with over-long lines: exit 0", run(args, long_in, long_out) == 0);
    check_true("... every prediction = the named stream's (the 8192-byte row kept)",
               differing_lines(p[3], long_out, &lines) == 0 && lines == rows + 1);
    static const int LONG_LINES[2] = {7, 9};
    for (int i = 0; i < 2; i++) {
        char name[96];
        snprintf(cmd, sizeof cmd, "grep -q 'stdin:%d: line longer than 8192 bytes (line "
                 "skipped)' %s/stderr.txt", LONG_LINES[i], base);
        snprintf(name, sizeof name, "line %d: over-long, reported with its number", LONG_LINES[i]);
        check_true(name, sh(cmd) == 0);
    }
    snprintf(cmd, sizeof cmd, "grep -q 'stdin:14: field 2 .not-a-number. is not a number' "
             "%s/stderr.txt", base);
    check_true("a bad line after them: its own line number", sh(cmd) == 0);
    snprintf(long_head, sizeof long_head, "%s/long_header.csv", base);
    snprintf(cmd, sizeof cmd, "{ echo 'N6705C exported datalog'; head -c 9000 /dev/zero | "
             "tr '\\0' x; echo; echo 'Sample,\"Curr avg 1\"'; } >%s", long_head);
    check_true("a preamble with an over-long line is written", sh(cmd) == 0);
    check_true("an over-long header line: exit 2", run(args, long_head, "/dev/null") == 2);
    snprintf(cmd, sizeof cmd, "grep -q 'stdin:2: header line longer than 8192 bytes' "
             "%s/stderr.txt", base);
    check_true("... naming its line", sh(cmd) == 0);

    snprintf(args, sizeof args, "sensing predict %s --stream", model);
    check_true("an export without --channels: exit 2", run(args, p[0], "/dev/null") == 2);
    snprintf(cmd, sizeof cmd, "grep -q 'N6705 CSV): name its channels with --channels' "
             "%s/stderr.txt", base);
    check_true("... saying --channels is needed", sh(cmd) == 0);
    snprintf(args, sizeof args, "sensing predict %s --stream --channels "
             "current=1,total=1,tap1=2,tap2=7", model);
    check_true("a channel the export lacks: exit 2", run(args, p[0], "/dev/null") == 2);
    snprintf(cmd, sizeof cmd, "grep -q -- '--channels tap2: stdin: no average voltage of output 7' "
             "%s/stderr.txt", base);
    check_true("... naming it", sh(cmd) == 0);

    int status = check_exit_status();
    snprintf(cmd, sizeof cmd, "%s -rf %s", status ? "echo kept" : "rm", base);
    if (system(cmd) != 0)
        return 1;
    return status;
}
