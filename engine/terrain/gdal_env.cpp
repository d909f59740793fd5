#include "terrain/gdal_env.h"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal.h>

#include <mutex>

namespace skyrelay {

void ensure_gdal_ready() {
  static std::once_flag once;
  std::call_once(once, [] {
    GDALAllRegister();
    CPLSetErrorHandler(CPLQuietErrorHandler);
  });
}

const char* last_gdal_error() {
  const char* msg = CPLGetLastErrorMsg();
  return msg ? msg : "";
}

}  // namespace skyrelay
