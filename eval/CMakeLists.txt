# stereocal_eval: see design.md. (Placeholder until the module's issue lands.)
add_library(stereocal_eval INTERFACE)
target_link_libraries(stereocal_eval INTERFACE stereocal_core)
