# rl: discrete CQL (config, algorithm, loss), the training pipeline, the learned policy
# and the compute set-up. cql.cpp includes <torch/torch.h> (and Eigen, for the
# gradient norm), compute.cpp <ATen/Parallel.h>, lanes.cpp <ATen/ThreadLocalState.h>;
# the public headers include no torch header (cql_impl.h, for the tensor maths, aside).
skyrelay_add_library(rl
  PUBLIC_DEPS skyrelay::encoders skyrelay::dataset ${TORCH_LIBRARIES}
  PRIVATE_DEPS Eigen3::Eigen ${CMAKE_DL_LIBS})
# The optimizer's element-wise pass (cql.cpp) vectorises its sqrt only without errno, and
# rounds the same in each of its CPU-specific versions only without contracted FMAs.
target_compile_options(skyrelay_rl PRIVATE -fno-math-errno -ffp-contract=off)
