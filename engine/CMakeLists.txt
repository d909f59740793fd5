# Engine modules, in dependency order. The engine never links libtorch.
add_subdirectory(core)
add_subdirectory(terrain)
add_subdirectory(propagation)
add_subdirectory(raycast)
add_subdirectory(coverage)
add_subdirectory(relay)
