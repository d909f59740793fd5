# core: units, geometry types, errors, atomic outputs, hashing, progress interface.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/core/version.h @ONLY)
skyrelay_add_library(core PRIVATE_DEPS OpenSSL::Crypto)
target_include_directories(skyrelay_core PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
