/* powerlog.c — the three Keysight power-log layouts (interfaces.md §1). */
#include "samples.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

int samples_log_format_parse(const char *text, samples_log_format *out)
{
    static const char *const names[] = {"dlog", "n6705-csv", "14585a-csv"};
    for (int i = 0; i < 3; i++)
        if (!strcmp(text, names[i])) {
            *out = (samples_log_format)i;
            return 0;
        }
    return -1;
}

const char *samples_log_format_name(samples_log_format f)
{
    return f == SAMPLES_LOG_DLOG ? "dlog" : f == SAMPLES_LOG_N6705_CSV ? "n6705-csv" : "14585a-csv";
}

void samples_log_column_name(samples_log_format format, const samples_log_column *c, char *out,
                             size_t out_size)
{
    if (format == SAMPLES_LOG_14585A_CSV)
        snprintf(out, out_size, "File1 Instrument A Channel %d %s Avg", c->output,
                 c->is_current ? "Current" : "Voltage");
    else
        snprintf(out, out_size, "%s avg %d", c->is_current ? "Curr" : "Volt", c->output);
}

static void put_be32(FILE *fp, float v)
{
    uint32_t u;
    memcpy(&u, &v, 4);
    unsigned char b[4] = {(unsigned char)(u >> 24), (unsigned char)(u >> 16),
                          (unsigned char)(u >> 8), (unsigned char)u};
    fwrite(b, 1, 4, fp);
}

static void put_be64(FILE *fp, uint64_t u)
{
    unsigned char b[8];
    for (int i = 0; i < 8; i++)
        b[i] = (unsigned char)(u >> (56 - 8 * i));
    fwrite(b, 1, 8, fp);
}

/* The dlog header: one <channel> per output used, the sense flags telling
 * which of its quantities follow in each sample. */
static int write_dlog(FILE *fp, double interval_s, size_t n_samples, size_t n_columns,
                      const samples_log_column *columns, const double *values, const char *path,
                      core_error *err)
{
    /* Columns must come grouped by output, voltage before current. */
    for (size_t c = 1; c < n_columns; c++) {
        const samples_log_column *a = &columns[c - 1], *b = &columns[c];
        if (b->output < a->output || (b->output == a->output && b->is_current <= a->is_current))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s: dlog columns must be in output order, voltage before "
                                  "current",
                                  path);
    }
    fprintf(fp, "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"no\" ?>\n"
                "<dlog>\n<version>1.0</version>\n<frame>\n<identity>\n"
                "<vendor>Agilent Technologies</vendor>\n<model>N6705B</model>\n"
                "<serial>MY50001234</serial>\n<fwrev>D.01.09</fwrev>\n</identity>\n");
    for (int out = 1; out <= 4; out++) {
        int volt = 0, curr = 0;
        for (size_t c = 0; c < n_columns; c++)
            if (columns[c].output == out) {
                curr |= columns[c].is_current;
                volt |= !columns[c].is_current;
            }
        if (!volt && !curr)
            continue;
        fprintf(fp,
                "<channel id=\"%d\">\n<ident>\n<model>N6781A</model>\n<serial>MY5000%04d</serial>\n"
                "</ident>\n<sense_curr>%d</sense_curr>\n<sense_volt>%d</sense_volt>\n"
                "<sense_minmax>0</sense_minmax>\n<ovoltage>12.000000</ovoltage>\n"
                "<ocurrent>0.300000</ocurrent>\n<1ua>0</1ua>\n<crange>auto</crange>\n"
                "<vrange>auto</vrange>\n</channel>\n",
                out, 1000 + out, curr, volt);
    }
    fprintf(fp, "<tint>%.8f</tint>\n<iint>0</iint>\n<time>1598977189</time>\n"
                "<trigger><source>immediate</source><offset>0</offset></trigger>\n"
                "</frame>\n</dlog>\n",
            interval_s);
    put_be64(fp, (uint64_t)n_samples);
    for (size_t i = 0; i < n_samples * n_columns; i++)
        put_be32(fp, (float)values[i]);
    return 0;
}

static void write_n6705_csv(FILE *fp, double interval_s, size_t n_samples, size_t n_columns,
                            const samples_log_column *columns, const double *values)
{
    fprintf(fp, "N6705B exported datalog\n\n\"Sample interval: %.8g\"\n\"Trigger sample: 0\"\n"
                "\"Date: Tue Sep  1 16:19:49 2020\"\n\nSample",
            interval_s);
    for (size_t c = 0; c < n_columns; c++) {
        char name[96];
        samples_log_column_name(SAMPLES_LOG_N6705_CSV, &columns[c], name, sizeof name);
        fprintf(fp, ",\"%s\"", name);
    }
    fputc('\n', fp);
    for (size_t i = 0; i < n_samples; i++) {
        fprintf(fp, "%zu", i);
        for (size_t c = 0; c < n_columns; c++)
            fprintf(fp, ",%.6g", values[i * n_columns + c]);
        fputc('\n', fp);
    }
}

static void write_14585a_csv(FILE *fp, double interval_s, size_t n_samples, size_t n_columns,
                             const samples_log_column *columns, const double *values)
{
    fprintf(fp, "14585A Exported Waveform\r\nSampling Period:%.8g\r\nDate:09/01/2020 16:19:49\r\nTime",
            interval_s);
    for (size_t c = 0; c < n_columns; c++) {
        char name[96];
        samples_log_column_name(SAMPLES_LOG_14585A_CSV, &columns[c], name, sizeof name);
        fprintf(fp, ",%s", name);
    }
    fputs("\r\n", fp);
    for (size_t i = 0; i < n_samples; i++) {
        fprintf(fp, "%.7E", (double)i * interval_s);
        for (size_t c = 0; c < n_columns; c++)
            fprintf(fp, ",%.5E", values[i * n_columns + c]);
        fputs("\r\n", fp);
    }
}

int samples_log_write(const char *path, samples_log_format format, double interval_s,
                      size_t n_samples, size_t n_columns, const samples_log_column *columns,
                      const double *values, core_error *err)
{
    if (!(interval_s > 0) || n_columns == 0)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: power log needs a positive interval and a column", path);
    for (size_t c = 0; c < n_columns; c++)
        if (columns[c].output < 1 || columns[c].output > 4)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: output %d: expected 1 to 4",
                                  path, columns[c].output);
    core_atomic_file f;
    if (core_atomic_open(&f, path, "wb", err))
        return -1;
    int rc = 0;
    if (format == SAMPLES_LOG_DLOG)
        rc = write_dlog(f.fp, interval_s, n_samples, n_columns, columns, values, path, err);
    else if (format == SAMPLES_LOG_N6705_CSV)
        write_n6705_csv(f.fp, interval_s, n_samples, n_columns, columns, values);
    else
        write_14585a_csv(f.fp, interval_s, n_samples, n_columns, columns, values);
    if (rc) {
        core_atomic_abort(&f);
        return -1;
    }
    return core_atomic_commit(&f, err);
}
