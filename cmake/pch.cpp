// The one source of the targets that compile a precompiled header (cmake/build_speed.cmake).
