#include "core.h"

#include <stdarg.h>
#include <string.h>

void core_error_clear(core_error *err)
{
    if (!err)
        return;
    err->status = 0;
    err->message[0] = '\0';
}

int core_error_set(core_error *err, int status, const char *fmt, ...)
{
    if (!err || err->status != 0)
        return -1;
    err->status = status;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    va_end(ap);
    return -1;
}

void core_error_prefix(core_error *err, const char *fmt, ...)
{
    if (!err || err->status == 0)
        return;
    char prefix[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(prefix, sizeof prefix, fmt, ap);
    va_end(ap);
    char joined[sizeof err->message];
    size_t n = strlen(prefix);
    if (n >= sizeof joined)
        n = sizeof joined - 1;
    memcpy(joined, prefix, n);
    size_t rest = strlen(err->message);
    if (rest > sizeof joined - 1 - n)
        rest = sizeof joined - 1 - n;
    memcpy(joined + n, err->message, rest);
    joined[n + rest] = '\0';
    memcpy(err->message, joined, sizeof joined);
}
