#include "core.h"

#include <string.h>
#include <unistd.h>

void core_progress_start(core_progress *p, const char *label, double total)
{
    memset(p, 0, sizeof *p);
    snprintf(p->label, sizeof p->label, "%s", label);
    p->total = total;
    p->is_tty = isatty(STDERR_FILENO);
    p->last_percent = -1;
}

void core_progress_update(core_progress *p, double done)
{
    if (p->total <= 0)
        return;
    int percent = (int)(100.0 * done / p->total);
    if (percent > 100)
        percent = 100;
    if (percent < 0)
        percent = 0;
    if (p->is_tty) {
        if (percent == p->last_percent)
            return;
        int filled = percent * 30 / 100;
        char bar[31];
        memset(bar, '#', (size_t)filled);
        memset(bar + filled, '.', (size_t)(30 - filled));
        bar[30] = '\0';
        fprintf(stderr, "\r%-20s [%s] %3d%%", p->label, bar, percent);
    } else {
        if (p->last_percent >= 0 && percent / 10 == p->last_percent / 10)
            return;
        fprintf(stderr, "%s: %d%%\n", p->label, percent);
    }
    p->last_percent = percent;
}

void core_progress_finish(core_progress *p)
{
    if (p->is_tty)
        fprintf(stderr, "\r%-20s [%s] done\n", p->label, "##############################");
    else
        fprintf(stderr, "%s: done\n", p->label);
}
