# Warnings and sanitizers as interface targets (STYLE.md habit 9). They are build settings of
# pointvis's own targets, applied with pointvis_use_build_flags(), never part of any target's
# usage requirements: a consumer's compile line never sees -Wall, -Werror or -fsanitize.
add_library(pointvis_warnings INTERFACE)
target_compile_options(pointvis_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
  -Wimplicit-fallthrough>)
if(POINTVIS_WARNINGS_AS_ERRORS)
  target_compile_options(pointvis_warnings INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-Werror>)
  # GCC 12 reports impossible overlaps inside std::string's operator+ at -O2 (GCC bug 105329,
  # fixed in 13); it stays a warning there rather than failing the build.
  target_compile_options(pointvis_warnings INTERFACE
    $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-error=restrict>)
endif()

set(POINTVIS_SANITIZER_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer
  -fno-sanitize-recover=undefined)
add_library(pointvis_sanitizers INTERFACE)
if(POINTVIS_SANITIZE)
  target_compile_options(pointvis_sanitizers INTERFACE ${POINTVIS_SANITIZER_FLAGS})
  target_link_options(pointvis_sanitizers INTERFACE -fsanitize=address,undefined)
endif()

# Applies the warnings and (with POINTVIS_SANITIZE) the sanitizers to one of pointvis's targets.
# PRIVATE and build-tree only ($<BUILD_INTERFACE:>), so they never appear in the installed
# package. On the static library CMake still passes a PRIVATE dependency's *link* options on to
# whatever links it (as $<LINK_ONLY:...>): that is what makes a sanitized libpointvis.a link into
# a test or a parent project; its compile options stay with the library.
function(pointvis_use_build_flags target)
  target_link_libraries(${target} PRIVATE
    $<BUILD_INTERFACE:pointvis_warnings> $<BUILD_INTERFACE:pointvis_sanitizers>)
endfunction()
