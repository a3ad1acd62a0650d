/* stream_input.c — the input side of `smalab sensing predict MODEL --stream`:
 * stdin's header (signals.csv-style names, or the power-log export's own
 * header, interfaces.md §1) and each line as the sample the streaming
 * predictor takes (time_s, current_A, then the named voltages).
 *
 * A logger export is read as sync reads the same file (sync_log_open_buffer
 * on the header lines, sync_log_find for the channels), so a channel means
 * the same column in `run` and here: `--channels` gives the recording.yaml
 * mapping (current and voltages by output number or column name).
 */
#include "app.h"
#include "core.h"
#include "sync.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

size_t app_split_fields(char *line, char **fields, size_t max)
{
    size_t n = 0;
    line[strcspn(line, "\r\n")] = '\0';
    for (char *p = line; n < max;) {
        while (*p == ' ' || *p == '"')
            p++;
        fields[n++] = p;
        char *comma = strchr(p, ',');
        char *end = comma ? comma : p + strlen(p);
        while (end > p && (end[-1] == ' ' || end[-1] == '"'))
            end--;
        if (!comma) {
            *end = '\0';
            break;
        }
        *end = '\0';
        p = comma + 1;
    }
    return n;
}

/* ------------------------------------------------------------- channels */

/* One `KEY=REF` of an inline --channels list: REF an output number or a
 * column name (as channels: in recording.yaml). */
static int inline_channel(const char *item, app_stream_channels *c, core_error *err)
{
    const char *eq = strchr(item, '=');
    if (!eq || eq == item || !eq[1])
        return core_error_set(err, CORE_EXIT_USAGE,
                              "--channels: '%s' is not KEY=OUTPUT or KEY=COLUMN "
                              "(e.g. current=1,total=1,tap1=2)", item);
    core_channel_ref ref = {0, ""};
    char *end;
    long out = strtol(eq + 1, &end, 10);
    if (!*end && out > 0 && out < 1000)
        ref.output = (int)out;
    else
        snprintf(ref.name, sizeof ref.name, "%s", eq + 1);
    size_t key_len = (size_t)(eq - item);
    if (key_len == 7 && !strncmp(item, "current", 7)) {
        c->current = ref;
        return 0;
    }
    if (c->n_voltages == APP_STREAM_MAX_VOLTAGES || key_len >= sizeof c->voltages[0].label)
        return core_error_set(err, CORE_EXIT_USAGE, "--channels: too many voltages or a name "
                              "too long at '%s'", item);
    core_named_channel *v = &c->voltages[c->n_voltages++];
    snprintf(v->label, sizeof v->label, "%.*s", (int)key_len, item);
    v->ref = ref;
    return 0;
}

int app_stream_channels_parse(const char *spec, app_stream_channels *c, core_error *err)
{
    memset(c, 0, sizeof *c);
    c->current.output = 1; /* the manifest's default */
    c->given = 1;
    struct stat st;
    if (!strchr(spec, '=') && stat(spec, &st) == 0) {
        core_recording rec;
        if (core_recording_load(&rec, spec, err))
            return -1;
        c->current = rec.current;
        c->n_voltages = rec.n_voltages < APP_STREAM_MAX_VOLTAGES ? rec.n_voltages
                                                                  : APP_STREAM_MAX_VOLTAGES;
        memcpy(c->voltages, rec.voltages, c->n_voltages * sizeof c->voltages[0]);
        core_recording_free(&rec);
        return 0;
    }
    char copy[2048];
    snprintf(copy, sizeof copy, "%s", spec);
    for (char *save = NULL, *item = strtok_r(copy, ",", &save); item;
         item = strtok_r(NULL, ",", &save))
        if (inline_channel(item, c, err))
            return -1;
    return 0;
}

/* ---------------------------------------------------------------- lines */

int app_stream_read_line(FILE *fp, char *line, core_error *err)
{
    size_t n = 0;
    int c = EOF, too_long = 0;
    /* byte by byte, not fgets: a NUL inside a line cannot hide its end */
    while ((c = getc(fp)) != EOF) {
        if (n < APP_STREAM_LINE_MAX)
            line[n++] = (char)c;
        else
            too_long = 1;
        if (c == '\n')
            break;
    }
    line[n] = '\0';
    if (too_long)
        return core_error_set(err, CORE_EXIT_FAILURE, "line longer than %d bytes",
                              APP_STREAM_LINE_MAX);
    return n > 0;
}

/* --------------------------------------------------------------- header */

/* The first field of a line, unquoted, is `word` (case aside). */
static int first_field_is(const char *line, const char *word)
{
    while (*line == ' ' || *line == '"')
        line++;
    size_t n = strlen(word);
    return !strncasecmp(line, word, n) && (line[n] == ',' || line[n] == '"');
}

/* A sync channel lookup whose failure is a usage error naming the key. */
static int find_channel(const sync_log_info *log, const core_channel_ref *ref, sync_quantity q,
                        const char *key, int *field, core_error *err)
{
    int k = sync_log_find(log, ref, q, err);
    if (k < 0) {
        core_error_prefix(err, "--channels %s: ", key);
        err->status = CORE_EXIT_USAGE;
        return -1;
    }
    *field = log->field_of_column[k];
    return 0;
}

/* The export's channels as the predictor's columns. */
static int map_export(app_stream_input *in, const sync_log_info *log,
                      const app_stream_channels *c, core_error *err)
{
    if (!c->given)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "stdin: a power-log export header (%s): name its channels with "
                              "--channels RECORDING (its recording.yaml channels:) or "
                              "--channels current=1,total=1,tap1=2,...",
                              log->format == SYNC_LOG_N6705_CSV ? "N6705 CSV" : "14585A CSV");
    in->raw = 1;
    in->sample_time = !log->has_time_column;
    in->interval_s = log->interval_s;
    in->trigger_sample = log->trigger_sample;
    in->n_fields = log->n_fields;
    in->field_of[0] = log->time_column_index;
    snprintf(in->names[0], sizeof in->names[0], "time_s");
    snprintf(in->names[1], sizeof in->names[1], "current_A");
    if (find_channel(log, &c->current, SYNC_QUANTITY_CURRENT, "current", &in->field_of[1], err))
        return -1;
    in->n_columns = 2;
    for (size_t i = 0; i < c->n_voltages; i++, in->n_columns++) {
        snprintf(in->names[in->n_columns], sizeof in->names[0], "%s", c->voltages[i].label);
        if (find_channel(log, &c->voltages[i].ref, SYNC_QUANTITY_VOLTAGE, c->voltages[i].label,
                         &in->field_of[in->n_columns], err))
            return -1;
    }
    return 0;
}

/* signals.csv-style names: every column passes through under its own name. */
static int map_named(app_stream_input *in, char *line, core_error *err)
{
    char *fields[APP_STREAM_MAX_COLUMNS];
    size_t n = app_split_fields(line, fields, APP_STREAM_MAX_COLUMNS);
    in->n_fields = in->n_columns = n;
    for (size_t i = 0; i < n; i++) {
        if (strlen(fields[i]) >= sizeof in->names[i])
            return core_error_set(err, CORE_EXIT_USAGE, "stdin:1: column name '%.40s...' too long",
                                  fields[i]);
        snprintf(in->names[i], sizeof in->names[i], "%s", fields[i]);
        in->field_of[i] = (int)i;
    }
    return 0;
}

int app_stream_input_open(app_stream_input *in, FILE *fp, const app_stream_channels *c,
                          core_error *err)
{
    memset(in, 0, sizeof *in);
    char line[APP_STREAM_LINE_MAX + 1], head[65536];
    size_t used = 0;
    int got;
    while ((got = app_stream_read_line(fp, line, err)) != 0) {
        in->header_lines++;
        if (got < 0) { /* a header cannot be read with a line missing */
            core_error_prefix(err, "stdin:%zu: header ", in->header_lines);
            err->status = CORE_EXIT_USAGE;
            return -1;
        }
        size_t len = strlen(line);
        if (in->header_lines == 1 && strstr(line, "time_s"))
            return map_named(in, line, err);
        if (used + len >= sizeof head || in->header_lines > 20)
            break;
        memcpy(head + used, line, len);
        used += len;
        head[used] = '\0';
        int time_header = first_field_is(line, "Time");
        if (!time_header && !first_field_is(line, "Sample"))
            continue;
        /* A 14585A export without "Sampling Period:" needs no interval here
         * (its Time column is the time), but sync wants one to open it. */
        static const char period[] = "Sampling Period:1\n";
        if (time_header && !strstr(head, "Sampling Period:") && used + sizeof period < sizeof head) {
            memmove(head + sizeof period - 1, head, used);
            memcpy(head, period, sizeof period - 1);
            used += sizeof period - 1;
        }
        sync_log_info log;
        if (sync_log_open_buffer(&log, head, used, "stdin", err))
            return -1;
        return map_export(in, &log, c, err);
    }
    return core_error_set(err, CORE_EXIT_USAGE,
                          "stdin: %s: expected a header line time_s,current_A,<voltages> or a "
                          "power-log export's (N6705 \"Sample,...\" or 14585A \"Time,...\" within "
                          "20 lines)", in->header_lines ? "no header found" : "empty");
}

int app_stream_input_values(const app_stream_input *in, char *line, double *values,
                            core_error *err)
{
    char *fields[APP_STREAM_MAX_COLUMNS];
    size_t n = app_split_fields(line, fields, APP_STREAM_MAX_COLUMNS);
    if (n != in->n_fields)
        return core_error_set(err, CORE_EXIT_FAILURE, "%zu fields, the header has %zu", n,
                              in->n_fields);
    for (size_t j = 0; j < in->n_columns; j++) {
        const char *f = fields[in->field_of[j]];
        char *end = NULL;
        values[j] = strtod(f, &end);
        if (end == f || *end)
            return core_error_set(err, CORE_EXIT_FAILURE, "field %d '%s' is not a number",
                                  in->field_of[j] + 1, f);
    }
    if (in->sample_time) /* N6705: t = (Sample - trigger sample) x interval */
        values[0] = (values[0] - (double)in->trigger_sample) * in->interval_s;
    return 0;
}
