/* libFuzzer target: the Edgertronic sidecar parser and the frame clock on
 * arbitrary bytes. Must never crash, leak or read out of bounds. */
#include "capture.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    capture_sidecar sc;
    core_error err;
    core_error_clear(&err);
    if (capture_sidecar_parse((const char *)data, size, "fuzz.txt", &sc, &err) == 0) {
        capture_clock clk;
        core_error_clear(&err);
        if (capture_clock_from_sidecar(&sc, &clk, &err) == 0) {
            volatile double t = capture_clock_time(&clk, 1234.5);
            volatile double k = capture_clock_frame(&clk, 3.0);
            (void)t, (void)k;
        }
        capture_sidecar_find(&sc, "Frame count");
    }
    capture_sidecar_free(&sc);
    return 0;
}
