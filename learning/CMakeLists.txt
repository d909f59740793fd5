# learning: dataset (no libtorch), then encoders and discrete CQL (libtorch). See
# learning/README.md.
find_package(HDF5 REQUIRED COMPONENTS C)
add_subdirectory(dataset)
if(SKYRELAY_BUILD_LEARNING)
  find_package(Torch REQUIRED GLOBAL)  # GLOBAL: apps/, tests/ and benchmarks/ link its targets too
  add_subdirectory(encoders)
  add_subdirectory(rl)
  add_subdirectory(eval)
endif()
