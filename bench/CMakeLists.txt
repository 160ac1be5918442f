find_package(benchmark REQUIRED)
file(GLOB TANDEM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT TARGET tandem_sim_mujoco)
  list(FILTER TANDEM_BENCH_SOURCES EXCLUDE REGEX "/walker_bench\\.cpp$")
endif()
add_executable(tandem_bench ${TANDEM_BENCH_SOURCES})
if(TARGET tandem_sim_mujoco)
  target_link_libraries(tandem_bench PRIVATE tandem_sim_mujoco)
endif()
target_link_libraries(tandem_bench PRIVATE ${TANDEM_EXPORTED_TARGETS} benchmark::benchmark benchmark::benchmark_main
                                           tandem_warnings)
target_compile_definitions(tandem_bench PRIVATE TANDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The long adversarial run of the supervisor's per-step guarantee (docs/safety.md): not a Google
# Benchmark, a plain program sharing the stream generator of the property tests.
add_executable(tandem_adversarial adversarial/adversarial_main.cpp)
target_include_directories(tandem_adversarial PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(tandem_adversarial PRIVATE tandem_runtime nlohmann_json::nlohmann_json Threads::Threads
                                                 tandem_warnings)
target_compile_definitions(tandem_adversarial PRIVATE TANDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
