add_subdirectory(updraft)
