cmake_minimum_required(VERSION 3.25)
project(appell VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(APPELL_BUILD_TESTS "Build the GoogleTest suites" ON)

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
pkg_check_modules(CONSOLE_BRIDGE REQUIRED IMPORTED_TARGET console_bridge)
find_package(nlohmann_json 3 REQUIRED)
find_package(assimp REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)
# The evaluator's kernel (one file) is built for this machine's widest vectors and holds that
# many samples side by side; the rest of the build stays generic, so that generated files and
# renders are the same bit for bit either way. Off: a portable build with 2 lanes (SSE2).
option(APPELL_NATIVE "Build the evaluator's kernel for this machine's CPU (-march=native)" ON)
set(APPELL_LANES 2)
set(APPELL_KERNEL_OPTIONS "")
if(APPELL_NATIVE)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS -march=native)
  check_cxx_source_compiles("#ifndef __AVX512F__\n#error\n#endif\nint main() {}" APPELL_HAS_AVX512)
  check_cxx_source_compiles("#ifndef __AVX2__\n#error\n#endif\nint main() {}" APPELL_HAS_AVX2)
  unset(CMAKE_REQUIRED_FLAGS)
  set(APPELL_KERNEL_OPTIONS -march=native)
  # Loops over the derivative orders, where these are constants (the unrolled passes), unrolled
  # whole: at GCC's default limit (200 instructions a loop) the longer ones stayed loops that
  # indexed their locals through memory, read the binomials from a table and branched on the
  # order. The batched pass is then 15 % faster with AVX-512's 32 registers and 4 % with AVX2's
  # 16; a 2-lane kernel (16 registers, no FMA) spills more and was 20 % slower, so it keeps
  # the default.
  if(APPELL_HAS_AVX512 OR APPELL_HAS_AVX2)
    list(APPEND APPELL_KERNEL_OPTIONS --param=max-completely-peeled-insns=2000)
  endif()
  if(APPELL_HAS_AVX512)
    set(APPELL_LANES 8)
  elseif(APPELL_HAS_AVX2)
    set(APPELL_LANES 4)
    # AVX2's instructions and 16 vector registers only, also where AVX-512 is there but turned
    # off (-DAPPELL_HAS_AVX512=OFF): else its 32 registers would serve the 4-lane kernel.
    list(APPEND APPELL_KERNEL_OPTIONS -mno-avx512f)
  endif()
endif()
message(STATUS "appell: evaluator kernel with ${APPELL_LANES} lanes")

# Every folder of server/ is one library; dependencies point app -> api -> {trajectory, model} -> engine.
set(APPELL_ENGINE_SOURCES
  server/engine/model.cpp
  server/engine/data.cpp
  server/engine/forward_kinematics.cpp
  server/engine/differential_matrix.cpp
  server/engine/evaluator.cpp
  server/engine/forward_dynamics.cpp
  server/engine/evaluator_kernel.cpp)
add_library(appell_engine ${APPELL_ENGINE_SOURCES})
target_include_directories(appell_engine PUBLIC server)
# The kernel: the machine's vectors, FMAs; the auto-vectorizers off, since the packing is
# explicit (one sample's 3-vectors: vec3.hpp; samples side by side: lanes.hpp) and GCC's own
# packing of scalar 3-vectors stalled on store forwarding.
set_source_files_properties(server/engine/evaluator_kernel.cpp PROPERTIES COMPILE_OPTIONS
  "${APPELL_KERNEL_OPTIONS};-ffp-contract=fast;-fno-tree-slp-vectorize;-fno-tree-loop-vectorize")
target_compile_definitions(appell_engine PUBLIC APPELL_LANES=${APPELL_LANES})
# libmvec: glibc's vector sin/cos for the SIMD lanes (engine/lanes.hpp)
target_link_libraries(appell_engine PUBLIC Eigen3::Eigen mvec)

# The reference routes the tests hold the evaluator against (MATH.md §3–§9 in the world frame,
# the paper's matrix form, the trace form): linked by the tests and benchmarks only.
add_library(appell_reference
  server/engine/reference/motion_derivatives.cpp
  server/engine/reference/acceleration_energy.cpp
  server/engine/reference/generalized_forces.cpp
  server/engine/reference/trace_form.cpp
  server/engine/reference/matrix_form.cpp)
target_link_libraries(appell_reference PUBLIC appell_engine)

add_library(appell_model
  server/model/urdf_loader.cpp
  server/model/mesh.cpp
  server/model/mass_properties.cpp
  server/model/catalog.cpp
  server/model/visuals.cpp
  server/model/mesh_builder.cpp
  server/model/fanuc_lrmate.cpp)
target_compile_definitions(appell_model PRIVATE APPELL_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
target_link_libraries(appell_model PUBLIC appell_engine nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::URDFDOM PkgConfig::TINYXML2 PkgConfig::CONSOLE_BRIDGE assimp::assimp)

add_library(appell_trajectory
  server/trajectory/polynomial.cpp
  server/trajectory/spline.cpp
  server/trajectory/smoothing_spline.cpp
  server/trajectory/simulation.cpp
  server/trajectory/bspline.cpp
  server/trajectory/hermite_segments.cpp
  server/trajectory/optimization.cpp
  server/trajectory/validation.cpp)
find_package(Boost 1.74 REQUIRED)  # header-only: Boost.Odeint integrates the simulations
find_package(NLopt 2.7 REQUIRED)   # SLSQP and L-BFGS: motion design
target_link_libraries(appell_trajectory PUBLIC appell_engine PRIVATE Boost::headers NLopt::nlopt)

# The off-screen renderer: scene (no GL), OSMesa drawing, PNG through libpng. libOSMesa is
# opened at the first render (dlopen, its own GL entry points: never also link -lGL), not
# linked: loading it and LLVM costs a process ~60 ms. Its headers come from osmesa.pc.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)
add_library(appell_render
  server/render/image.cpp
  server/render/scene.cpp
  server/render/offscreen.cpp
  server/render/png.cpp
  server/render/contact_sheet.cpp)
target_include_directories(appell_render PRIVATE ${OSMESA_INCLUDE_DIRS})
target_link_libraries(appell_render PUBLIC appell_engine appell_model PRIVATE ${CMAKE_DL_LIBS} PkgConfig::LIBPNG)

add_library(appell_api
  server/api/csv_table.cpp
  server/api/json_body.cpp
  server/api/errors.cpp
  server/api/json_fields.cpp
  server/api/model_source.cpp
  server/api/model_document.cpp
  server/api/mesh_document.cpp
  server/api/presets.cpp
  server/api/trajectory_request.cpp
  server/api/evaluation.cpp
  server/api/sensor.cpp
  server/api/duration_tuning.cpp
  server/api/motion_design.cpp
  server/api/ros_messages.cpp
  server/api/energy_request.cpp
  server/api/request_memory.cpp)
find_package(yaml-cpp 0.7 REQUIRED)  # ROS messages as `ros2 topic echo` prints them
target_link_libraries(appell_api PUBLIC appell_engine appell_model appell_trajectory nlohmann_json::nlohmann_json PRIVATE yaml-cpp)
# The OpenAPI document and the inline-URDF cache (api data and support for server/http).
target_sources(appell_api PRIVATE server/api/openapi.cpp server/api/urdf_cache.cpp)
# Render requests (PNG of a pose, frames of a trajectory).
target_sources(appell_api PRIVATE server/api/render_request.cpp)
target_link_libraries(appell_api PUBLIC appell_render)

# cpp-httplib is Debian's prebuilt library: its pkg-config defines must be used as they are.
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(appell_http
  server/http/connections.cpp
  server/http/handlers.cpp
  server/http/server.cpp)
target_compile_definitions(appell_http PRIVATE APPELL_VERSION="${PROJECT_VERSION}")
target_link_libraries(appell_http PUBLIC appell_api PkgConfig::CPP_HTTPLIB)

# The commands of `appell` (a library, so that the tests call them too), and main().
add_library(appell_app
  server/app/serve_command.cpp
  server/app/jsonl_command.cpp
  server/app/render_command.cpp
  server/app/report_command.cpp
  server/app/svg_plot.cpp)
target_compile_definitions(appell_app PRIVATE APPELL_WEB_DIR="${PROJECT_SOURCE_DIR}/web")
target_link_libraries(appell_app PUBLIC appell_http appell_render)
add_executable(appell server/app/main.cpp)
# Writes the generated bundled models (tests check the committed files are its output).
add_executable(appell_make_models server/app/make_models.cpp)
target_link_libraries(appell_make_models PRIVATE appell_model)
target_link_libraries(appell PRIVATE appell_app)

if(APPELL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
