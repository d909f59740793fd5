// EmbreeErrorCheck: per-thread, per-call Embree error state (see embree_check.h).
#include "raycast/embree_check.h"

#include "core/error.h"

namespace skyrelay::raycast_detail {
namespace {

/// Message of the first Embree error on this thread since the last check, and the
/// checker it belongs to (a thread may serve several devices).
struct ThreadMessage {
  const void* owner = nullptr;
  std::string text;
};
thread_local ThreadMessage t_message;

}  // namespace

const char* rtc_error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "RTC_ERROR_NONE";
    case RTC_ERROR_UNKNOWN: return "RTC_ERROR_UNKNOWN";
    case RTC_ERROR_INVALID_ARGUMENT: return "RTC_ERROR_INVALID_ARGUMENT";
    case RTC_ERROR_INVALID_OPERATION: return "RTC_ERROR_INVALID_OPERATION";
    case RTC_ERROR_OUT_OF_MEMORY: return "RTC_ERROR_OUT_OF_MEMORY";
    case RTC_ERROR_UNSUPPORTED_CPU: return "RTC_ERROR_UNSUPPORTED_CPU";
    case RTC_ERROR_CANCELLED: return "RTC_ERROR_CANCELLED";
  }
  return "RTC_ERROR_?";
}

void EmbreeErrorCheck::install(RTCDevice device) {
  device_ = device;
  rtcGetDeviceError(device_);  // start clean on this thread
  rtcSetDeviceErrorFunction(device_, &EmbreeErrorCheck::callback, this);
}

void EmbreeErrorCheck::callback(void* user, RTCError, const char* str) noexcept {
  // Embree calls this on the thread of the failing call. Keep the first message, like
  // Embree keeps the first code; never throw out of the callback.
  try {
    if (t_message.owner == user && !t_message.text.empty()) return;
    t_message.owner = user;
    t_message.text = str ? str : "";
  } catch (...) {
    t_message.owner = nullptr;
  }
}

void EmbreeErrorCheck::check(const char* step) const {
  const RTCError code = rtcGetDeviceError(device_);  // reads and clears this thread's code
  std::string text;
  if (t_message.owner == this) {
    text.swap(t_message.text);
    t_message.owner = nullptr;
  }
  if (code == RTC_ERROR_NONE) return;
  throw RunError(std::string("Embree error during ") + step + ": " + rtc_error_name(code) +
                 (text.empty() ? "" : ": " + text));
}

}  // namespace skyrelay::raycast_detail
