# The real-time application (Vulkan renderer, editor, profiler) arrives with the engine issue; until then
# the target exists so that the layout and the link graph are in place.
add_library(arap_engine INTERFACE)
target_link_libraries(arap_engine INTERFACE arap_core)
