# stereocal_selfcal: see design.md. (Placeholder until the module's issue lands.)
add_library(stereocal_selfcal INTERFACE)
target_link_libraries(stereocal_selfcal INTERFACE stereocal_core)
