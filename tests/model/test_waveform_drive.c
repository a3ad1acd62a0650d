/* test_waveform_drive.c — the waveform grammar of interfaces.md §2 and the
 * currents of spec §3.4, against their closed forms. */
#include "check.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int parse_fails_naming(const char *spec, const char *token)
{
    model_drive d;
    core_error err;
    core_error_clear(&err);
    int rc = model_drive_parse(&d, spec, &err);
    printf("     %s -> %s\n", spec, err.message);
    return rc != 0 && err.status == CORE_EXIT_USAGE && strstr(err.message, token) != NULL;
}

int main(void)
{
    model_drive d;
    core_error err;
    core_error_clear(&err);
    check_true("step parses", model_drive_parse(&d, "step:floor=0.038,peak=0.198,start=2,width=10", &err) == 0);
    check_near("step before", model_drive_current(&d, 1.999), 0.038, 1e-15);
    check_near("step on", model_drive_current(&d, 2.0), 0.198, 1e-15);
    check_near("step end", model_drive_current(&d, 11.999), 0.198, 1e-15);
    check_near("step off", model_drive_current(&d, 12.0), 0.038, 1e-15);
    double bp[8];
    check_true("step breakpoints", model_drive_breakpoints(&d, bp, 8) == 2 && bp[0] == 2 && bp[1] == 12);
    check_near("step end time", model_drive_end_s(&d), 12.0, 1e-15);

    check_true("sine parses", model_drive_parse(&d, "sine:floor=0.038,peak=0.198,start=2,period=40,cycles=0.8", &err) == 0);
    check_near("sine at start", model_drive_current(&d, 2.0), 0.038, 1e-15);
    check_near("sine at half period (peak)", model_drive_current(&d, 22.0), 0.198, 1e-15);
    check_near("sine at a quarter", model_drive_current(&d, 12.0), 0.038 + 0.160 * 0.5, 1e-15);
    check_near("sine after 0.8 cycles", model_drive_current(&d, 34.0), 0.038, 1e-15);
    check_near("sine end time", model_drive_end_s(&d), 34.0, 1e-12);

    check_true("trapezoid parses", model_drive_parse(&d, "trapezoid:peak=0.2,floor=0.038,start=2,rise=8,hold=10,fall=8", &err) == 0);
    check_near("trapezoid mid-rise", model_drive_current(&d, 6.0), 0.038 + 0.162 * 0.5, 1e-15);
    check_near("trapezoid hold", model_drive_current(&d, 15.0), 0.2, 1e-15);
    check_near("trapezoid mid-fall", model_drive_current(&d, 24.0), 0.038 + 0.162 * 0.5, 1e-15);
    check_near("trapezoid after", model_drive_current(&d, 40.0), 0.038, 1e-15);
    check_true("trapezoid breakpoints", model_drive_breakpoints(&d, bp, 8) == 4 && bp[3] == 28);

    core_series *s = core_series_create(3);
    s->time_s[0] = -1, s->time_s[1] = 0, s->time_s[2] = 2;
    s->value[0] = 0.038, s->value[1] = 0.038, s->value[2] = 0.198;
    model_drive_from_series(&d, s);
    check_near("series interpolates", model_drive_current(&d, 1.0), 0.118, 1e-15);
    check_near("series holds its end", model_drive_current(&d, 5.0), 0.198, 1e-15);
    check_near("series end time", model_drive_end_s(&d), 2.0, 0);
    core_series_destroy(s);

    /* model_drive_read_csv: columns by name, errors naming file:line. */
    FILE *f = fopen("test_waveform_current.csv", "w");
    fprintf(f, "current_A,voltage_V,time_s\r\n0.038,1,-1.5\r\n0.198,2,0.5\r\n0.1,3,2\r\n");
    fclose(f);
    s = model_drive_read_csv("test_waveform_current.csv", &err);
    check_true("current CSV read (CRLF, columns in any order)", s && s->n == 3);
    if (s) {
        check_near("current CSV time", s->time_s[0], -1.5, 0);
        check_near("current CSV value", s->value[1], 0.198, 0);
        core_series_destroy(s);
    }
    const char *bad[][2] = {{"time_s,current_A\n0,0.1\n0,0.2\n", ":3:"},
                            {"time_s,current_A\n0,0.1\n1,x\n", ":3:"},
                            {"time,current\n0,0.1\n", ":1:"},
                            {"time_s,current_A\n0,0.1\n", "at least 2"}};
    for (int k = 0; k < 4; k++) {
        f = fopen("test_waveform_current.csv", "w");
        fputs(bad[k][0], f);
        fclose(f);
        core_error_clear(&err);
        s = model_drive_read_csv("test_waveform_current.csv", &err);
        printf("     -> %s\n", err.message);
        check_true("bad current CSV rejected naming the place",
                   !s && err.status == CORE_EXIT_USAGE && strstr(err.message, bad[k][1]));
        core_series_destroy(s);
    }
    remove("test_waveform_current.csv");

    check_true("unknown kind named", parse_fails_naming("square:floor=0,peak=1", "square"));
    check_true("unknown key named", parse_fails_naming("step:floor=0.038,peak=0.198,start=2,widht=10", "widht=10"));
    check_true("bad number named", parse_fails_naming("step:floor=0.038,peak=0.1x,start=2,width=10", "peak=0.1x"));
    check_true("missing key named", parse_fails_naming("step:floor=0.038,peak=0.198,start=2", "width"));
    check_true("repeated key named", parse_fails_naming("step:floor=0.038,floor=0.1,peak=0.198,start=2,width=1", "floor=0.1"));
    check_true("no '=' named", parse_fails_naming("sine:floor=0,peak=1,start=0,period,cycles=1", "period"));
    check_true("empty parameter list", parse_fails_naming("step", "step"));
    check_true("negative width rejected", parse_fails_naming("step:floor=0,peak=1,start=0,width=-1", "durations"));
    return check_exit_status();
}
