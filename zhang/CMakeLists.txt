# stereocal_zhang: see design.md. (Placeholder until the module's issue lands.)
add_library(stereocal_zhang INTERFACE)
target_link_libraries(stereocal_zhang INTERFACE stereocal_core)
