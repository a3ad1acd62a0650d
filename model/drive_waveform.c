/* drive_waveform.c — the drive current I(t): the synthetic waveforms of
 * interfaces.md §2 / spec §3.4, or a recorded series. */
#include "model.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

typedef struct drive_key {
    const char *name;
    size_t offset;
} drive_key;

static const drive_key COMMON_KEYS[] = {{"floor", offsetof(model_drive, floor_A)},
                                        {"peak", offsetof(model_drive, peak_A)},
                                        {"start", offsetof(model_drive, start_s)}};
static const drive_key STEP_KEYS[] = {{"width", offsetof(model_drive, width_s)}};
static const drive_key SINE_KEYS[] = {{"period", offsetof(model_drive, period_s)},
                                      {"cycles", offsetof(model_drive, cycles)}};
static const drive_key TRAP_KEYS[] = {{"rise", offsetof(model_drive, rise_s)},
                                      {"hold", offsetof(model_drive, hold_s)},
                                      {"fall", offsetof(model_drive, fall_s)}};

static const char *const USAGE =
    "expected step:floor=A,peak=A,start=S,width=S | sine:floor=A,peak=A,start=S,period=S,cycles=N"
    " | trapezoid:floor=A,peak=A,start=S,rise=S,hold=S,fall=S";

/* Finds `name` among the kind's keys; returns its slot or -1. */
static int key_slot(const drive_key *extra, size_t n_extra, const char *name, size_t len,
                    size_t *offset)
{
    for (size_t i = 0; i < 3 + n_extra; i++) {
        const drive_key *k = i < 3 ? &COMMON_KEYS[i] : &extra[i - 3];
        if (strlen(k->name) == len && !strncmp(k->name, name, len)) {
            *offset = k->offset;
            return (int)i;
        }
    }
    return -1;
}

int model_drive_parse(model_drive *d, const char *spec, core_error *err)
{
    memset(d, 0, sizeof *d);
    const char *colon = strchr(spec, ':');
    size_t kind_len = colon ? (size_t)(colon - spec) : strlen(spec);
    const drive_key *extra;
    size_t n_extra;
    if (kind_len == 4 && !strncmp(spec, "step", 4)) {
        d->kind = MODEL_DRIVE_STEP, extra = STEP_KEYS, n_extra = 1;
    } else if (kind_len == 4 && !strncmp(spec, "sine", 4)) {
        d->kind = MODEL_DRIVE_SINE, extra = SINE_KEYS, n_extra = 2;
    } else if (kind_len == 9 && !strncmp(spec, "trapezoid", 9)) {
        d->kind = MODEL_DRIVE_TRAPEZOID, extra = TRAP_KEYS, n_extra = 3;
    } else {
        return core_error_set(err, CORE_EXIT_USAGE, "waveform '%s': unknown kind '%.*s'; %s",
                              spec, (int)kind_len, spec, USAGE);
    }
    if (!colon)
        return core_error_set(err, CORE_EXIT_USAGE, "waveform '%s': no parameters; %s", spec,
                              USAGE);
    unsigned seen = 0;
    const char *tok = colon + 1;
    for (;;) {
        const char *end = strchr(tok, ',');
        size_t len = end ? (size_t)(end - tok) : strlen(tok);
        const char *eq = memchr(tok, '=', len);
        size_t offset;
        int slot = eq ? key_slot(extra, n_extra, tok, (size_t)(eq - tok), &offset) : -1;
        if (slot < 0)
            return core_error_set(err, CORE_EXIT_USAGE,
                                  "waveform '%s': bad token '%.*s' (unknown key or no '='); %s",
                                  spec, (int)len, tok, USAGE);
        char num[64];
        size_t nlen = len - (size_t)(eq + 1 - tok);
        double value;
        if (nlen >= sizeof num || (memcpy(num, eq + 1, nlen), num[nlen] = '\0',
                                   core_parse_double(num, &value)))
            return core_error_set(err, CORE_EXIT_USAGE,
                                  "waveform '%s': bad number in token '%.*s'", spec, (int)len,
                                  tok);
        if (seen & (1u << slot))
            return core_error_set(err, CORE_EXIT_USAGE, "waveform '%s': token '%.*s' repeats a key",
                                  spec, (int)len, tok);
        seen |= 1u << slot;
        *(double *)((char *)d + offset) = value;
        if (!end)
            break;
        tok = end + 1;
    }
    for (size_t i = 0; i < 3 + n_extra; i++) {
        if (!(seen & (1u << i)))
            return core_error_set(err, CORE_EXIT_USAGE, "waveform '%s': missing key '%s'; %s",
                                  spec, i < 3 ? COMMON_KEYS[i].name : extra[i - 3].name, USAGE);
    }
    int bad = d->floor_A < 0.0 || d->peak_A < 0.0;
    if (d->kind == MODEL_DRIVE_STEP)
        bad |= !(d->width_s > 0.0);
    if (d->kind == MODEL_DRIVE_SINE)
        bad |= !(d->period_s > 0.0) || !(d->cycles > 0.0);
    if (d->kind == MODEL_DRIVE_TRAPEZOID)
        bad |= d->rise_s < 0.0 || d->hold_s < 0.0 || d->fall_s < 0.0;
    if (bad)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "waveform '%s': currents must be >= 0 and durations > 0", spec);
    return 0;
}

void model_drive_from_series(model_drive *d, const core_series *s)
{
    memset(d, 0, sizeof *d);
    d->kind = MODEL_DRIVE_SERIES;
    d->series = s;
}

double model_drive_current(const model_drive *d, double t_s)
{
    double t = t_s - d->start_s, amp = d->peak_A - d->floor_A;
    switch (d->kind) {
    case MODEL_DRIVE_STEP:
        return d->floor_A + (t >= 0.0 && t < d->width_s ? amp : 0.0);
    case MODEL_DRIVE_SINE:
        if (t < 0.0 || t >= d->cycles * d->period_s)
            return d->floor_A;
        return d->floor_A + amp * 0.5 * (1.0 - cos(2.0 * M_PI * t / d->period_s));
    case MODEL_DRIVE_TRAPEZOID:
        if (t < 0.0)
            return d->floor_A;
        if (t < d->rise_s)
            return d->floor_A + amp * t / d->rise_s;
        t -= d->rise_s;
        if (t < d->hold_s)
            return d->peak_A;
        t -= d->hold_s;
        if (t < d->fall_s)
            return d->peak_A - amp * t / d->fall_s;
        return d->floor_A;
    case MODEL_DRIVE_SERIES:
        return core_series_interp(d->series, t_s);
    }
    return d->floor_A;
}

size_t model_drive_breakpoints(const model_drive *d, double *t_s, size_t max)
{
    double b[4];
    size_t n = 0;
    b[n++] = d->start_s;
    if (d->kind == MODEL_DRIVE_STEP)
        b[n++] = d->start_s + d->width_s;
    else if (d->kind == MODEL_DRIVE_SINE)
        b[n++] = d->start_s + d->cycles * d->period_s;
    else if (d->kind == MODEL_DRIVE_TRAPEZOID) {
        b[n++] = d->start_s + d->rise_s;
        b[n++] = d->start_s + d->rise_s + d->hold_s;
        b[n++] = d->start_s + d->rise_s + d->hold_s + d->fall_s;
    } else
        n = 0;
    for (size_t i = 0; i < n && i < max; i++)
        t_s[i] = b[i];
    return n;
}

double model_drive_end_s(const model_drive *d)
{
    double b[4];
    size_t n = model_drive_breakpoints(d, b, 4);
    if (d->kind == MODEL_DRIVE_SERIES)
        return d->series && d->series->n ? d->series->time_s[d->series->n - 1] : 0.0;
    return b[n - 1];
}
