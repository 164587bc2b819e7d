add_subdirectory(python)
add_subdirectory(view)
add_subdirectory(conformance)
