/* libFuzzer target: the N6705 CSV power-log reader (sync), with its seeds in
 * tests/fuzz/seeds/n6705_csv/. */
#include "fuzz_sync_log.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return fuzz_sync_log("n6705_csv", data, size);
}
