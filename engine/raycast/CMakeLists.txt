# raycast: the only module that includes Embree. Heightfield mesh with curvature, batched LOS.
skyrelay_add_library(raycast
  PUBLIC_DEPS skyrelay::terrain
  PRIVATE_DEPS embree TBB::tbb)
