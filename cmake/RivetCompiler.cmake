# Compiler settings shared by every first-party target, carried by one interface target so
# that nothing is set directory-wide.
find_program(RIVET_CCACHE ccache)
if(RIVET_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${RIVET_CCACHE})
endif()

add_library(rivet_build_options INTERFACE)
# Includes are rooted at the repository: #include "core/image/frame.h".
target_include_directories(rivet_build_options INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_options(rivet_build_options INTERFACE -Wall -Wextra -Wpedantic)
if(RIVET_WERROR)
  target_compile_options(rivet_build_options INTERFACE -Werror)
endif()
if(RIVET_SANITIZE)
  target_compile_options(rivet_build_options INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(rivet_build_options INTERFACE -fsanitize=address,undefined)
endif()
