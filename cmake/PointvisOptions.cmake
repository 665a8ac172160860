# Warnings and sanitizers as interface targets (STYLE.md habit 9): linked by our own targets only,
# so nothing leaks into a user's build.
add_library(pointvis_warnings INTERFACE)
target_compile_options(pointvis_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
  -Wimplicit-fallthrough>)
if(POINTVIS_WARNINGS_AS_ERRORS)
  target_compile_options(pointvis_warnings INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-Werror>)
endif()

add_library(pointvis_sanitizers INTERFACE)
if(POINTVIS_SANITIZE)
  target_compile_options(pointvis_sanitizers INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(pointvis_sanitizers INTERFACE -fsanitize=address,undefined)
endif()
