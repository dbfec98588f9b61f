// SPDX-License-Identifier: MIT
// Small helpers shared by the unit tests: float rounding unit, byte-level "untouched" checks.
#ifndef UNIT_UTIL_HPP
#define UNIT_UTIL_HPP

#include <cstring>
#include <type_traits>

namespace unit
{

// Unit roundoff of IEEE-754 binary32 (round to nearest): |fl(x op y) - x op y| <= kU |x op y|.
constexpr double kU = 0x1p-24;

// An object of T whose every byte is 0xA5: a refused call must leave it so.
template <class T> T sentinel()
{
    static_assert(std::is_trivially_copyable<T>::value, "byte image needs a trivial type");
    T v;
    std::memset(static_cast<void *>(&v), 0xA5, sizeof v);
    return v;
}

// True when a and b hold the same bytes (padding included: refusals must not write at all).
template <class T> bool same_bytes(const T &a, const T &b)
{
    static_assert(std::is_trivially_copyable<T>::value, "byte image needs a trivial type");
    return std::memcmp(&a, &b, sizeof a) == 0;
}

} // namespace unit

#endif // UNIT_UTIL_HPP
