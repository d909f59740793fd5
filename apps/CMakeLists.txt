add_subdirectory(skyrelay)
