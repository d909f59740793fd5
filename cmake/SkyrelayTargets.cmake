# Shared build settings as INTERFACE targets, linked PRIVATE by every skyrelay target.

add_library(skyrelay_warnings INTERFACE)
add_library(skyrelay::warnings ALIAS skyrelay_warnings)
target_compile_options(skyrelay_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wnon-virtual-dtor -Wno-missing-field-initializers>
  $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local>)

add_library(skyrelay_optimize INTERFACE)
add_library(skyrelay::optimize ALIAS skyrelay_optimize)
target_compile_options(skyrelay_optimize INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>)

if(SKYRELAY_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SKYRELAY_SANITIZE)
  add_compile_options(-fsanitize=${SKYRELAY_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${SKYRELAY_SANITIZE})
endif()

# skyrelay_add_library(<module> [EXCLUDE files...] [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Creates skyrelay_<module> (alias skyrelay::<module>) from every *.cpp in the calling
# directory but the EXCLUDE ones (built apart, e.g. with their own compile flags).
# Headers are included as "<module>/<file>.h" (engine/ is on the include path).
function(skyrelay_add_library name)
  cmake_parse_arguments(ARG "" "" "EXCLUDE;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  foreach(x IN LISTS ARG_EXCLUDE)
    list(REMOVE_ITEM sources ${CMAKE_CURRENT_SOURCE_DIR}/${x})
  endforeach()
  if(NOT sources)  # header-only so far
    add_library(skyrelay_${name} INTERFACE)
    add_library(skyrelay::${name} ALIAS skyrelay_${name})
    target_compile_features(skyrelay_${name} INTERFACE cxx_std_20)
    target_include_directories(skyrelay_${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
    target_link_libraries(skyrelay_${name} INTERFACE ${ARG_PUBLIC_DEPS})
    return()
  endif()
  add_library(skyrelay_${name} STATIC ${sources})
  add_library(skyrelay::${name} ALIAS skyrelay_${name})
  set_target_properties(skyrelay_${name} PROPERTIES LINKER_LANGUAGE CXX)
  target_compile_features(skyrelay_${name} PUBLIC cxx_std_20)
  target_include_directories(skyrelay_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_link_libraries(skyrelay_${name} PUBLIC ${ARG_PUBLIC_DEPS}
                        PRIVATE ${ARG_PRIVATE_DEPS} skyrelay::warnings skyrelay::optimize)
endfunction()

# skyrelay_add_test_suite(<name> LIBS ... [PROPERTIES ...]): one GoogleTest binary from
# every test_*.cpp in the calling directory, registered with gtest_discover_tests (with
# these ctest properties besides its label).
function(skyrelay_add_test_suite name)
  cmake_parse_arguments(ARG "" "" "LIBS;PROPERTIES" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  add_executable(${name} ${sources})
  target_compile_features(${name} PRIVATE cxx_std_20)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} skyrelay_test_support GTest::gtest GTest::gmock GTest::gtest_main
                        skyrelay::warnings skyrelay::optimize)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS ${name} ${ARG_PROPERTIES})
endfunction()
