#pragma once
// Embree error reporting for the raycast module: turns a failed Embree API call into a
// RunError, per call and per thread. Internal to engine/raycast (it includes Embree);
// no other module includes it.
#include <embree3/rtcore.h>

#include <string>

namespace skyrelay::raycast_detail {

/// Name of an Embree error code ("RTC_ERROR_INVALID_ARGUMENT", ...).
const char* rtc_error_name(RTCError code);

/// Per-call error checks on one Embree device. Embree keeps one error code per thread
/// and device, set by the first failing call since it was last read, and reading it
/// (rtcGetDeviceError) clears it; install() also routes Embree's message text for that
/// error into a per-thread slot. check() reads and clears both, so an error fails only
/// the step that caused it: every later step on the same device starts clean. Call
/// check() on the thread that made the Embree calls (in each TBB task that traces).
class EmbreeErrorCheck {
 public:
  /// Installs the device's error callback. The device must outlive this object's use.
  void install(RTCDevice device);
  /// Throws RunError("Embree error during <step>: <code>: <message>") if an Embree call
  /// on this device and thread failed since the last check (or install); else returns.
  void check(const char* step) const;

 private:
  static void callback(void* user, RTCError code, const char* str) noexcept;
  RTCDevice device_ = nullptr;
};

}  // namespace skyrelay::raycast_detail
