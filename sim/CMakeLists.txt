# stereocal_sim: see design.md. (Placeholder until the module's issue lands.)
add_library(stereocal_sim INTERFACE)
target_link_libraries(stereocal_sim INTERFACE stereocal_core)
