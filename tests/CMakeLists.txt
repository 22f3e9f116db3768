find_package(GTest REQUIRED)
include(GoogleTest)
pkg_check_modules(OROCOS_KDL REQUIRED IMPORTED_TARGET orocos-kdl)

# Test support: inline robot fixtures and the Orocos KDL reference (kdl_parser has no
# usable pkg-config file on Debian, so it is linked by name).
add_library(appell_test_support
  support/robots.cpp
  support/scratch.cpp
  support/kdl_reference.cpp)
target_include_directories(appell_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(appell_test_support PRIVATE APPELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(appell_test_support PUBLIC appell_engine appell_reference
  PRIVATE GTest::gtest PkgConfig::OROCOS_KDL kdl_parser urdfdom_model console_bridge)

# appell_test(NAME source... LIBS lib...): one GoogleTest executable, its tests registered with ctest.
function(appell_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} appell_test_support GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    APPELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" APPELL_BINARY="$<TARGET_FILE:appell>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

appell_test(engine_tests
  engine/closed_form_test.cpp
  engine/differential_matrix_test.cpp
  engine/routes_test.cpp
  engine/generalized_forces_test.cpp
  engine/evaluator_test.cpp
  engine/forward_dynamics_test.cpp
  LIBS appell_engine appell_model)

# Counts every heap allocation (operator new replaced, malloc wrapped at link time).
appell_test(allocation_tests engine/allocation_test.cpp LIBS appell_engine appell_model)
target_link_options(allocation_tests PRIVATE -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc)

appell_test(model_tests
  model/urdf_loader_test.cpp
  LIBS appell_model)

appell_test(mesh_tests model/mesh_test.cpp model/fanuc_model_test.cpp LIBS appell_model)

appell_test(trajectory_tests
  trajectory/polynomial_test.cpp
  trajectory/spline_test.cpp
  trajectory/simulation_test.cpp
  trajectory/bspline_test.cpp
  trajectory/optimization_test.cpp
  LIBS appell_trajectory appell_model)

appell_test(api_tests
  api/energy_request_test.cpp
  api/cli_test.cpp
  api/presets_test.cpp
  api/trajectory_request_test.cpp
  api/bundled_models_test.cpp
  api/pinned_responses_test.cpp
  api/published_robots_test.cpp
  api/simulation_test.cpp
  api/motion_design_test.cpp
  api/ros_import_test.cpp
  LIBS appell_api nlohmann_json::nlohmann_json)
add_dependencies(api_tests appell)

appell_test(http_tests http/http_test.cpp http/deploy_test.cpp LIBS appell_app)
add_dependencies(http_tests appell)

# Bad input and attacks against a real server and the CLI (their own executable).
appell_test(attack_tests attack/fuzz_test.cpp LIBS appell_http)
add_dependencies(attack_tests appell)

appell_test(render_tests render/render_test.cpp LIBS appell_api appell_render)
add_dependencies(render_tests appell)

# appell opens libOSMesa only when it renders (server/render/offscreen.cpp): linking it, or a
# library that needs it, would cost every process ~60 ms of start-up (ldd: direct and indirect).
add_test(NAME AppellDoesNotLinkOsMesa
  COMMAND sh -c "ldd \"$1\" | grep -q libc.so && ! ldd \"$1\" | grep -i 'osmesa\\|llvm'" sh $<TARGET_FILE:appell>)

find_package(benchmark REQUIRED)
# Google Benchmark of the engine against Orocos KDL and of a whole energy request (not a
# ctest): build/tests/appell_bench
add_executable(appell_bench bench/engine_bench.cpp bench/request_bench.cpp)
target_link_libraries(appell_bench PRIVATE appell_test_support appell_api benchmark::benchmark
  PkgConfig::OROCOS_KDL kdl_parser urdfdom_model console_bridge)
target_compile_definitions(appell_bench PRIVATE APPELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The kernel's floating-point operations per sample, counted (not a ctest): the engine's
# sources again with the count compiled in (lanes.hpp), the kernel built as in appell_engine.
list(TRANSFORM APPELL_ENGINE_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/ OUTPUT_VARIABLE flop_count_sources)
add_executable(appell_flops bench/flop_count.cpp ${flop_count_sources})
target_include_directories(appell_flops PRIVATE ${PROJECT_SOURCE_DIR}/server)
target_compile_definitions(appell_flops PRIVATE APPELL_COUNT_FLOPS APPELL_LANES=${APPELL_LANES})
target_link_libraries(appell_flops PRIVATE Eigen3::Eigen mvec)
get_source_file_property(kernel_options ${PROJECT_SOURCE_DIR}/server/engine/evaluator_kernel.cpp
  DIRECTORY ${PROJECT_SOURCE_DIR} COMPILE_OPTIONS)
set_source_files_properties(${PROJECT_SOURCE_DIR}/server/engine/evaluator_kernel.cpp PROPERTIES
  COMPILE_OPTIONS "${kernel_options}")

# Google Benchmark of the renderer (not a ctest): build/tests/appell_render_bench
add_executable(appell_render_bench bench/render_bench.cpp)
target_link_libraries(appell_render_bench PRIVATE appell_render benchmark::benchmark)
target_compile_definitions(appell_render_bench PRIVATE APPELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Browser tests of web/ (node's test runner; playwright-core from web/node_modules and Debian
# chromium, both installed by scripts/setup.sh): each file starts `appell serve` on a free port.
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE)
  add_test(NAME web_tests COMMAND ${NODE_EXECUTABLE} --test ${PROJECT_SOURCE_DIR}/tests/web/)
  set_tests_properties(web_tests PROPERTIES ENVIRONMENT "APPELL_BINARY=$<TARGET_FILE:appell>" TIMEOUT 900)
else()
  message(WARNING "node not found: the browser tests (tests/web) are not registered")
endif()
