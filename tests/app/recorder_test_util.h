// SPDX-License-Identifier: MIT
// Shared by the recorder's upload tests: a finished capture as the bytes a block upload sends.
#ifndef TESTS_APP_RECORDER_TEST_UTIL_H
#define TESTS_APP_RECORDER_TEST_UTIL_H

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

extern "C" {
#include "servo/app/recorder.h"
}

namespace apptest {

// The capture's words as the recorder reads them out, 4 little-endian bytes per word.
inline std::vector<uint8_t> recorder_bytes(recorder_t *r)
{
    recorder_header_t h;
    EXPECT_EQ(recorder_header(r, &h), SERVO_OK);
    std::vector<uint32_t> w((size_t)h.words);
    EXPECT_EQ(recorder_read_words(r, 0, w.data(), h.words), SERVO_OK);
    std::vector<uint8_t> b;
    for (uint32_t v : w) {
        for (int i = 0; i < 4; ++i) {
            b.push_back((uint8_t)(v >> (8 * i)));
        }
    }
    return b;
}

} // namespace apptest

#endif
