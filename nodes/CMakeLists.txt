# colcon's way into the Rust nodes (package.xml): cargo builds them in the repository's own
# target directory (shared with `cargo run` and `cargo test`, so nothing is built twice),
# scripts/install.sh --no-build installs binaries, params, urdf, bags and the launch file
# into the install prefix, and ament_package() adds the ament index entry and environment
# hooks that `ros2 run` and `ros2 launch` rely on.
#
#   colcon build --base-paths nodes msgs                    # Jazzy
#   colcon build --base-paths nodes msgs --cmake-args "-DHSR_CARGO_ARGS=--no-default-features;--features;humble"
cmake_minimum_required(VERSION 3.16)
project(hsr_handover NONE)
find_package(ament_cmake REQUIRED)

set(HSR_CARGO_ARGS "" CACHE STRING "extra options for cargo build (a CMake list)")
option(HSR_CARGO_BUILD "build with cargo; OFF installs the binaries already in \$CARGO_TARGET_DIR/release" ON)
get_filename_component(HSR_REPO "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)

if(HSR_CARGO_BUILD)
  find_program(CARGO cargo REQUIRED)
  add_custom_target(hsr_handover_cargo ALL
    COMMAND "${CARGO}" build --release -p hsr_handover_nodes --bins ${HSR_CARGO_ARGS}
    WORKING_DIRECTORY "${HSR_REPO}"
    USES_TERMINAL
    COMMENT "cargo build --release -p hsr_handover_nodes")
endif()

install(CODE "
  execute_process(
    COMMAND \"${HSR_REPO}/scripts/install.sh\" --no-build \"\${CMAKE_INSTALL_PREFIX}\"
    RESULT_VARIABLE rc)
  if(rc)
    message(FATAL_ERROR \"scripts/install.sh failed (\${rc})\")
  endif()")

ament_package()
