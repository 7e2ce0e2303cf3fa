// Time for the ARCOS driver and the emulator: a steady clock whose `now` is always passed in, so
// tests step simulated time and nothing here reads a clock itself.
#pragma once

#include <chrono>

namespace cadre::arcos {
using Clock = std::chrono::steady_clock;
using TimePoint = Clock::time_point;
using Millis = std::chrono::milliseconds;
}  // namespace cadre::arcos
